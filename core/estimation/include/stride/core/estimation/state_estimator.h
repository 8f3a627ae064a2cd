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
/// Real-time safe: update() does no heap allocation and no OS call.

#include <array>

#include "stride/core/model/dynamics.h"
#include "stride/core/status.h"

namespace stride::core::estimation {

using model::Side;
using model::Vec3;
using model::Mat3;

/// One cycle of sensor readings. Units and frames in the names.
struct Measurements {
  double t_s = 0.0;  ///< sample time (monotonic), s
  /// Drive readings in actuator order (robot_indices.h): 0..7 leg joints, 8..11 ankle drives.
  /// The ankle drives' angles are not model states (point feet) and are not used.
  std::array<double, model::kNumActuators> joint_pos_rad{};
  std::array<double, model::kNumActuators> joint_vel_radps{};
  std::array<double, model::kNumActuators> joint_torque_Nm{};
  std::array<double, 4> quat_WT{1.0, 0.0, 0.0, 0.0};  ///< IMU: torso orientation in Ground, w x y z
  std::array<double, 3> omega_T_radps{};                ///< IMU: torso angular rate, torso frame
  /// Foot force sensors: force of the ground on each foot, Ground frame, N ([0] left, [1] right).
  std::array<std::array<double, 3>, model::kNumLegs> foot_force_W_N{};
};

/// Gait phase as the contact sensors see it (stride/core/legs.h).
using ::stride::core::Phase;

/// The estimate. Ground-frame quantities carry _W; ICS-frame ones carry _ics.
struct Estimate {
  model::VecQ q;  ///< full model coordinates (robot_indices.h)
  model::VecU u;  ///< full model speeds
  Mat3 R_WT;      ///< torso orientation
  Vec3 p_W_torso_m;     ///< torso frame origin (hip centre)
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
  Vec3 c_ics_m;        ///< CoM relative to the stance foot
  Vec3 cdot_ics_mps;
  Vec3 p_ics_swing_m;  ///< swing foot (the non-stance foot) relative to the stance foot
  Vec3 v_ics_swing_mps;
};

/// Tunables (defaults for the 78 kg robot).
struct EstimatorConfig {
  double contact_on_N = 60.0;   ///< contact when fz rises above (about 8 % of the weight)
  double contact_off_N = 25.0;  ///< no contact when fz falls below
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

  [[nodiscard]] const Estimate& estimate() const noexcept { return est_; }
  /// The model kinematics at the estimated q, u (forward_kinematics done;
  /// M and h are not): the low level reuses it.
  [[nodiscard]] model::Data& data() noexcept { return data_; }
  [[nodiscard]] const model::Data& data() const noexcept { return data_; }

 private:
  void solve_pose(const Measurements& m) noexcept;
  void fill_ics() noexcept;

  const model::Model& model_;
  EstimatorConfig config_;
  model::Data data_;
  Estimate est_;
  std::array<Vec3, model::kNumLegs> anchor_W_m_{};  ///< pinned foot positions
  double t_transition_s_ = 0.0;
  double t_prev_s_ = 0.0;
  bool ready_ = false;
};

/// Yaw of a rotation matrix (ZYX convention), rad.
[[nodiscard]] double yaw_of(const Mat3& R) noexcept;

}  // namespace stride::core::estimation
