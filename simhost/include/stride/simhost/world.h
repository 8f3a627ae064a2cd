#pragma once
/// @file
/// The simulated robot on its ground: the Simbody model of robot_model.h plus the
/// point-foot contact, the 12 actuator inputs and external pushes, stepped at a
/// fixed step that divides the 2.5 ms control period (DESIGN.md section 6).
///
/// This header does not include Simbody (pimpl), so code that mixes it with C++20
/// headers (drivers/, firmware/) needs neither Simbody nor NDEBUG tricks.
///
/// Frames and units: Ground (world) z up, x forward, y left; SI units in names.
/// q / u follow robot_model.h and core/model/robot_indices.h exactly.
/// Actuator order (core/model/robot_indices.h): 0..2 left hip x,y,z, 3 left knee,
/// 4..6 right hip, 7 right knee, 8 left foot roll (tau_x about Ground x), 9 left foot
/// pitch (tau_y about Ground y), 10/11 right foot roll/pitch. Joint torques are the
/// generalised forces of the Gimbal / Pin coordinates (torque about each serial
/// joint axis, on the child, reacted on the parent). Foot torques are the moment the
/// ground applies to the shank at the foot point, only while the foot is in contact,
/// clamped to |tau_x| <= w_f fz and |tau_y| <= l_f fz (a positive tau_y accelerates
/// the CoM forward, +x; a positive tau_x accelerates it toward -y).
///
/// Contact (per point foot, in Ground):
/// - normal: fz = max(0, k_n d - b_n vz) with penetration d = -z_foot > 0;
/// - tangential: a spring-damper to a rest point p0 set at touchdown,
///   f_t = -k_t (p_xy - p0) - b_t v_xy; if |f_t| > mu fz the foot slips: f_t is
///   scaled onto the cone and p0 is moved so that the spring-damper gives exactly
///   that force (rest-point reset);
/// - yaw: a torsional spring-damper to a rest heading psi0 set at touchdown, limited
///   to |tau_z| <= mu_r fz with the same reset on slip.
/// The contact forces are computed at the start of each step from the state there
/// and held over the step (explicit, as SemiExplicitEuler evaluates them anyway).
///
/// Determinism: single-threaded, no clocks, no randomness: the same sequence of
/// calls gives bitwise-identical states.
/// Not real-time safe (Simbody allocates); the simulator is not on the robot.

#include <array>
#include <cstdint>
#include <memory>

#include "stride/tables/constants.h"

namespace stride::simhost {

/// Contact model parameters. Defaults give a 2.6 mm static deflection per foot
/// standing, a near-critically damped normal response and stay stable at h = 0.5 ms.
struct ContactParams {
  double k_normal_Npm = 1.5e5;       ///< normal stiffness
  double b_normal_Nspm = 2.0e3;      ///< normal damping
  double k_tangent_Npm = 1.0e5;      ///< friction spring
  double b_tangent_Nspm = 1.0e3;     ///< friction damper
  double mu = stride::tables::kFriction;  ///< Coulomb friction coefficient
  double k_yaw_Nmprad = 300.0;       ///< torsional friction spring
  double b_yaw_Nmsprad = 5.0;        ///< torsional friction damper
  double mu_yaw_m = stride::tables::kYawFriction_m;  ///< |tau_z| <= mu_yaw fz
  double foot_half_width_m = stride::tables::kFootHalfWidth_m;    ///< w_f: |tau_x| <= w_f fz
  double foot_half_length_m = stride::tables::kFootHalfLength_m;  ///< l_f: |tau_y| <= l_f fz
};

/// World construction parameters.
struct WorldConfig {
  /// Fixed integration step [s]; must divide the control period (2.5 ms) exactly.
  double step_s = 0.5e-3;
  ContactParams contact{};
  /// IMU location in the torso frame [m] (axes aligned with the torso frame).
  std::array<double, 3> p_T_imu_m{0.0, 0.0, 0.20};
};

inline constexpr int kNumActuators = 12;
inline constexpr int kNumJointDrives = 8;

/// The ground truth of one foot.
struct FootTruth {
  std::array<double, 3> p_W_m{};         ///< foot point position
  std::array<double, 3> v_W_mps{};       ///< foot point velocity
  std::array<double, 3> f_W_N{};         ///< force of the ground on the foot
  std::array<double, 3> tau_W_Nm{};      ///< moment of the ground on the foot (x, y: actuated, z: yaw friction)
  std::array<double, 2> p0_W_m{};        ///< friction rest point (valid in contact)
  bool in_contact = false;               ///< penetrating the ground (d > 0)
  bool slipping = false;                 ///< friction cone or yaw limit reached this step
};

/// Everything the simulator knows at one instant (sampled at control-period boundaries).
struct GroundTruth {
  double t_s = 0.0;
  std::array<double, 15> q{};
  std::array<double, 14> u{};
  std::array<double, 3> p_W_com_m{};      ///< whole-robot CoM
  std::array<double, 3> v_W_com_mps{};
  std::array<double, 3> p_W_torso_com_m{};  ///< torso CoM (fall criterion, push point)
  std::array<double, 4> quat_WT{1, 0, 0, 0};  ///< torso orientation w, x, y, z
  std::array<double, 3> omega_T_radps{};  ///< torso angular velocity, torso frame (gyro)
  std::array<double, 3> f_T_imu_mps2{};   ///< specific force at the IMU, torso frame (accelerometer)
  double tilt_rad = 0.0;                  ///< angle between torso z and world z
  std::array<FootTruth, 2> foot{};        ///< [0] left, [1] right
  std::array<double, kNumActuators> tau_cmd{};      ///< inputs as given
  std::array<double, kNumActuators> tau_applied{};  ///< after the contact clamps (joints: as given)
  std::array<double, 3> f_W_push_N{};     ///< push force on the torso CoM
  std::int64_t steps = 0;                 ///< integration steps since reset
  bool diverged = false;                  ///< integration failed (state frozen since); a fall
  /// Stick-figure points in Ground [m], for pictures: kPoint* order.
  std::array<std::array<double, 3>, 7> points_W_m{};
};

/// Order of GroundTruth::points_W_m.
enum StickPoint : int {
  kPointTorsoTop = 0,  ///< (0, 0, 0.6) of the torso frame (top of the torso box)
  kPointLeftHip, kPointLeftKnee, kPointLeftFoot, kPointRightHip, kPointRightKnee, kPointRightFoot,
};

/// The simulated robot and ground. See the file comment.
class World {
 public:
  /// Builds the model; aborts with a message if step_s does not divide 2.5 ms.
  explicit World(const WorldConfig& config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Resets to the given q (quaternion normalised) and u, time 0, contact memory
  /// cleared, inputs zero.
  void reset(const std::array<double, 15>& q, const std::array<double, 14>& u);
  /// Resets to a symmetric standing pose: knees bent by knee_rad (hips pitched by
  /// -knee_rad/2 so the feet stay under the hips), feet just in static contact,
  /// torso upright at yaw 0, at rest, feet at (x_m, +/-0.10).
  void resetStanding(double knee_rad = 0.3, double x_m = 0.0, double y_m = 0.0);
  /// q of the standing pose used by resetStanding (no Simbody needed).
  [[nodiscard]] static std::array<double, 15> standingQ(double knee_rad, double x_m = 0.0,
                                                         double y_m = 0.0);

  /// Sets the 12 actuator inputs (held until changed). Non-finite values become 0.
  void setActuatorTorques(const std::array<double, kNumActuators>& tau);
  /// Sets the external force on the torso CoM, Ground frame [N] (held until changed).
  void setPushForce(const std::array<double, 3>& f_W_N);

  /// Advances by n_steps integration steps.
  void step(std::int64_t n_steps);
  /// Advances by dt_s, which must be a whole number of steps (rounded to nearest).
  void advance(double dt_s);

  /// Ground truth at the current time (recomputed lazily after each advance).
  [[nodiscard]] const GroundTruth& truth();
  [[nodiscard]] double time_s() const;
  [[nodiscard]] double step_s() const;
  [[nodiscard]] const WorldConfig& config() const;

  /// The Simbody side, for tests and the renderer (robot_model.h, needs Simbody).
  struct Impl;
  [[nodiscard]] Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace stride::simhost
