#pragma once
/// @file
/// State estimation from what the robot measures: 12 drive angles, velocities
/// and torques, the IMU (torso orientation and angular rate) and the two foot
/// force sensors. Estimates the torso pose and twist (so the full q, u of the
/// model), contact state, stance foot, phase and time since the last
/// transition, and the CoM and swing foot relative to the stance foot in the
/// ICS frame (DESIGN.md section 3), including the coronal mirror.
///
/// Method: the torso orientation and angular velocity are the IMU's. The torso
/// position comes from leg kinematics anchored at the stance foot: a foot that
/// touches down is pinned where the kinematics put it at that instant (its z
/// set to the flat ground, z = 0), and the torso is placed so that the stance
/// foot is at its pin. The torso velocity is the one that makes the feet in
/// contact stand still (averaged over both feet in double support). Contact is
/// a hysteresis on the sensed normal force.
///
/// ICS frame: origin at the stance foot (in double support, the foot that will
/// be stance next = the one that touched down last); x along the heading (the
/// torso yaw, latched at each transition so the frame does not turn within a
/// step); z up; y to the left of the heading multiplied by the mirror sign
/// (-1 for a left stance foot, +1 for a right one), so that +y always points
/// from the stance foot toward the swing side.
///
/// Optional refinements (EstimatorConfig, each off by default; with all of them
/// off the estimate is the one described above, bit for bit):
/// - joint velocity filter: a per-joint Kalman filter on angle and velocity
///   (constant-velocity model, white acceleration) fed by the reported angle
///   and velocity; its velocity replaces the reported one everywhere;
/// - IMU fusion: a linear Kalman filter on the IMU point's position and
///   velocity in Ground, driven by the accelerometer (rotated to Ground, gravity removed)
///   and corrected by each contact foot's kinematic position (its pin) and
///   velocity (zero), each weighted by a contact estimate that drops an
///   unloaded foot or one whose velocity disagrees with the filter (slip);
/// - debounced contact: a foot touches down when the force integral above
///   contact_on_N reaches contact_on_impulse_Ns, and lifts off only after its
///   force stays below contact_off_N for contact_off_hold_s (impact chatter
///   at touchdown gives one transition);
/// - tilt bias: while standing still (both feet loaded, low rates, specific
///   force near g), the gravity direction from the accelerometer is compared
///   with the AHRS attitude, averaged, and the (bounded) difference removed
///   from the attitude used afterwards.
///
/// Real-time safe: update() does no heap allocation and no OS call.

#include <array>

#include "stride/core/model/dynamics.h"
#include "stride/core/status.h"

namespace stride::core::estimation {

using model::Mat3;
using model::Side;
using model::Vec3;

/// One cycle of sensor readings. Units and frames in the names.
struct Measurements {
  double t_s = 0.0;  ///< sample time (monotonic), s
  /// Drive readings in actuator order (robot_indices.h): 0..7 leg joints, 8..11 ankle drives.
  /// The ankle drives' angles are not model states (point feet) and are not used.
  std::array<double, model::kNumActuators> joint_pos_rad{};
  std::array<double, model::kNumActuators> joint_vel_radps{};
  std::array<double, model::kNumActuators> joint_torque_Nm{};
  std::array<double, 4> quat_WT{1.0, 0.0, 0.0, 0.0};  ///< IMU: torso orientation in Ground, w x y z
  std::array<double, 3> omega_T_radps{};              ///< IMU: torso angular rate, torso frame
  /// Foot force sensors: force of the ground on each foot, Ground frame, N ([0] left, [1] right).
  std::array<std::array<double, 3>, model::kNumLegs> foot_force_W_N{};
  /// IMU accelerometer: specific force (acceleration minus gravity) at the IMU, torso frame.
  /// Read only by the IMU fusion and the tilt-bias estimate.
  std::array<double, 3> acc_T_mps2{0.0, 0.0, 9.81};
};

/// Gait phase as the contact sensors see it (stride/core/legs.h).
using ::stride::core::Phase;

/// The estimate. Ground-frame quantities carry _W; ICS-frame ones carry _ics.
struct Estimate {
  model::VecQ q;     ///< full model coordinates (robot_indices.h)
  model::VecU u;     ///< full model speeds
  Mat3 R_WT;         ///< torso orientation
  Vec3 p_W_torso_m;  ///< torso frame origin (hip centre)
  Vec3 v_W_torso_mps;
  Vec3 omega_W_torso_radps;

  std::array<bool, model::kNumLegs> contact{};  ///< per foot, [0] left
  Side stance = Side::kLeft;  ///< stance foot (double support: the one that touched down last)
  Phase phase = Phase::kDoubleSupport;
  double t_since_transition_s = 0.0;  ///< since phase or stance last changed
  int transitions = 0;                ///< count of phase/stance changes since reset

  Vec3 com_W_m, comdot_W_mps;
  std::array<Vec3, model::kNumLegs> p_W_foot_m, v_W_foot_mps;

  double heading_rad = 0.0;  ///< yaw of the ICS x axis (latched at the last transition)
  double mirror = -1.0;      ///< coronal mirror sign: -1 left stance, +1 right stance
  Vec3 c_ics_m;              ///< CoM relative to the stance foot
  Vec3 cdot_ics_mps;
  Vec3 p_ics_swing_m;  ///< swing foot (the non-stance foot) relative to the stance foot
  Vec3 v_ics_swing_mps;

  /// Weight of each foot's kinematic measurement in the IMU fusion, 0..1
  /// (1 = a loaded foot that stands still; 0 = swing, unloaded or slipping).
  /// Without the fusion: 1 for a foot in contact, 0 otherwise.
  std::array<double, model::kNumLegs> contact_weight{};
  /// Estimated AHRS tilt bias (world-frame rotation vector, z = 0), rad; zero
  /// unless the tilt-bias estimate is on. The attitude used is exp(-b) R_ahrs.
  Vec3 tilt_bias_W_rad = Vec3::Zero();
  /// Sensed normal force of each foot, low-pass filtered (first order,
  /// EstimatorConfig::fz_filter_tau_s), N: the load a foot really carries,
  /// against which the low level may bound its ankle torques. Read by nothing
  /// else in the estimate.
  std::array<double, model::kNumLegs> fz_filt_N{};
};

/// Tunables (defaults for the 78 kg robot).
struct EstimatorConfig {
  double contact_on_N = 60.0;   ///< contact when fz rises above (about 8 % of the weight)
  double contact_off_N = 25.0;  ///< no contact when fz falls below

  /// Debounced contact (off: a foot is in contact from the first sample above
  /// contact_on_N until the first below contact_off_N).
  bool debounce_contact = false;
  double contact_on_impulse_Ns = 0.3;  ///< touchdown once the integral of (fz - contact_on_N) >= this, N s
  double contact_off_hold_s = 0.010;   ///< lift-off once fz < contact_off_N for this long, s

  /// Per-joint Kalman filter on angle and velocity (off: the reported velocity is used).
  /// With the defaults: lag about 2.6 ms (2 Hz sine), white velocity noise attenuated about 3.5 times (RMS).
  bool filter_joint_vel = false;
  double joint_pos_sigma_rad = 1e-4;    ///< reported angle noise, 1 sigma, rad
  double joint_vel_sigma_radps = 0.04;  ///< reported velocity noise, 1 sigma, rad/s
  double joint_acc_sigma_radps2 =
      8.0;  ///< process: white joint acceleration, 1 sigma, rad/s^2 (lower: smoother, more lag)

  /// IMU fusion: Kalman filter on the torso position and velocity (off: the
  /// torso velocity is the one that makes the contact feet stand still).
  bool fuse_imu = false;
  double acc_sigma_mps2 = 0.5;       ///< process: accelerometer noise and bias, model error, 1 sigma, m/s^2
  double foot_pos_sigma_m = 0.005;   ///< a contact foot's kinematic torso position, 1 sigma, m
  double foot_vel_sigma_mps = 0.04;  ///< a contact foot's kinematic torso velocity, 1 sigma, m/s
  double contact_full_N = 150.0;     ///< the force weight ramps 0..1 over contact_off_N..this, N
  double slip_vel_mps =
      0.15;  ///< a foot whose velocity innovation exceeds this is down-weighted as (this/|r|)^4
  std::array<double, 3> p_T_imu_m{0.0, 0.0, 0.20};  ///< IMU position on the torso, torso frame, m

  /// AHRS tilt-bias estimate while standing still.
  bool estimate_tilt_bias = false;
  double still_rate_radps = 0.05;   ///< still: |omega| below this, rad/s
  double still_acc_tol_mps2 = 0.3;  ///< still: | |f| - g | below this, m/s^2
  double still_min_s = 0.5;         ///< still for this long before averaging, s
  double tilt_bias_tau_s = 2.0;     ///< averaging time constant, s
  double tilt_bias_max_rad = 0.06;  ///< bound on the estimated bias (about 3.4 deg), rad

  /// Time constant of Estimate::fz_filt_N, s (0: the raw reading).
  double fz_filter_tau_s = 0.005;
};

/// The estimator. Construct once; reset() then update() each cycle.
class StateEstimator {
 public:
  explicit StateEstimator(const model::Model& model, const EstimatorConfig& config = {}) noexcept;

  /// Starts from standing: the feet with force above contact_on_N are on the
  /// ground (z = 0); the torso's horizontal position is p_W_torso_xy_m. The
  /// initial stance foot is the more loaded one (left on a tie). Real-time safe.
  [[nodiscard]] Status reset(const Measurements& m, double x_W_torso_m = 0.0,
                             double y_W_torso_m = 0.0) noexcept;

  /// One cycle. On a non-finite input returns kNonFinite and leaves the
  /// estimate unchanged; before reset() returns kNotReady. Real-time safe.
  [[nodiscard]] Status update(const Measurements& m) noexcept;

  /// Sets the tilt-bias estimate (z ignored, bounded by tilt_bias_max_rad;
  /// non-finite input ignored), e.g. one estimated by another instance while
  /// the robot stood. reset() keeps the estimate. Used only with
  /// estimate_tilt_bias. Real-time safe.
  void set_tilt_bias(const Vec3& b_W_rad) noexcept;

  [[nodiscard]] const Estimate& estimate() const noexcept { return est_; }
  /// The model kinematics at the estimated q, u (forward_kinematics done;
  /// M and h are not): the low level reuses it.
  [[nodiscard]] model::Data& data() noexcept { return data_; }
  [[nodiscard]] const model::Data& data() const noexcept { return data_; }

 private:
  void solve_pose(const Measurements& m) noexcept;
  void fill_ics() noexcept;
  void update_contact(const Measurements& m, double dt) noexcept;
  void filter_joints(const Measurements& m, double dt) noexcept;
  void update_tilt_bias(const Measurements& m, double dt) noexcept;
  void fuse(const Measurements& m, double dt, const std::array<bool, model::kNumLegs>& was, const Mat3& R,
            const Vec3& omega_W, const std::array<Vec3, model::kNumLegs>& p_rel,
            const std::array<Vec3, model::kNumLegs>& v_rel) noexcept;

  const model::Model& model_;
  EstimatorConfig config_;
  model::Data data_;
  Estimate est_;
  std::array<Vec3, model::kNumLegs> anchor_W_m_{};  ///< pinned foot positions
  double t_transition_s_ = 0.0;
  double t_prev_s_ = 0.0;
  bool ready_ = false;

  // Debounced contact.
  std::array<double, model::kNumLegs> impulse_Ns_{};
  std::array<double, model::kNumLegs> below_s_{};
  // Joint filter: per-joint angle and velocity; one shared 2x2 covariance (same noise for all joints).
  std::array<double, model::kNumActuators> jq_rad_{}, jv_radps_{};
  Eigen::Matrix2d jP_ = Eigen::Matrix2d::Zero();
  // IMU fusion: x = [p_W_imu; v_W_imu], its covariance.
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();  ///< of the IMU point
  Eigen::Matrix<double, 6, 6> P_ = Eigen::Matrix<double, 6, 6>::Zero();
  // Tilt bias: low-passed gravity direction in Ground (through the AHRS), time still.
  Vec3 up_W_avg_ = Vec3::UnitZ();
  double still_s_ = 0.0;
  double up_n_ = 0.0;  ///< samples averaged (the average is cumulative until tilt_bias_tau_s is reached)
};

/// Yaw of a rotation matrix (ZYX convention), rad.
[[nodiscard]] double yaw_of(const Mat3& R) noexcept;

}  // namespace stride::core::estimation
