#pragma once
/// @file
/// The low-level controller (paper Section IV-B, DESIGN.md section 5): from the
/// high level's desired horizontal CoM acceleration and swing-foot
/// acceleration to the 12 actuator torques (robot_indices.h order: 8 joint
/// torques, then the roll/pitch torques of the left and right foot).
///
/// One step():
///  1. PD on the CoM height (to h above the stance foot) and on the torso
///     orientation (upright at the commanded yaw) give cddot_z,des and the
///     desired moment about the CoM; with the commanded horizontal CoM
///     acceleration they give the desired total reaction force
///     f = m (cddot_des - g) and moment n.
///  2. Contact wrenches: in double support the force distribution of
///     force_distribution.h (eqs. 36-39); in single support the stance foot
///     takes f and the torque n - (p - c) x f, clamped to the friction and CoP
///     limits (flagged when clamped).
///  3. DBFC (eq. 40): with the wrenches f^ known, find udot and the joint
///     torques tau_j from
///        M udot - S^T tau_j = -h + J_c^T f^          (14 rows)
///        J_i udot = pddot_i - Jdot_i u               (3 rows per foot)
///     by regularised weighted least squares. The 8 actuated rows of the
///     dynamics are met exactly by eliminating tau_j = (M udot + h - J_c^T f^)_j;
///     what is left is a 14x14 normal-equation solve (fixed-size LLT) of
///        min  w_base |(M udot + h - J_c^T f^)_base / m|^2
///           + w_stance sum_stance |J udot + Jdot u|^2
///           + w_swing |J_w udot + Jdot_w u - pddot_w,des - pddot_w,int|^2
///           + w_torso |omegadot_torso - alpha_des|^2
///           + eps_udot |udot_j + d_null u_j|^2 + eps_tau |tau_j(udot)|^2 .
///     The weights (DbfcWeights) rank the rows: the unactuated base rows and
///     the stance feet are near-hard (1e6), the swing foot next (1e5), the
///     torso attitude acceleration only shapes what the contacts leave free
///     (0.1), and the regularisers (1e-4 on joint accelerations, pulled toward
///     joint damping so the leg twists do not drift; 1e-6 on torques) pick
///     the smallest solution in the null space and keep the solve well posed
///     at singular (straight-knee) poses.
///  4. The swing-foot acceleration integrator (eq. 41): int += ki (pddot_des -
///     pddot_measured) dt, clamped, reset at every contact transition; the
///     measured acceleration is the finite difference of the estimated swing
///     foot velocity.
///  5. Torque limits (robot_params.h): joint torques clamped, foot torques
///     within the CoP limits of their normal force and the drive rating.
///
/// Frames: commands in Ground. Real-time safe: no heap, fixed-size Eigen,
/// bounded loops; non-finite results give zero torques and kNonFinite.

#include <array>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/force_distribution.h"
#include "stride/core/model/dynamics.h"
#include "stride/core/status.h"

namespace stride::core::lowlevel {

using model::VecU;

/// Weights of the DBFC least squares (see the file comment for the rows).
struct DbfcWeights {
  double base = 1e6;         ///< unactuated base rows, per (m/s^2)^2 (rows divided by m)
  double stance = 1e6;       ///< stance foot acceleration, per (m/s^2)^2
  double swing = 1e5;        ///< swing foot acceleration, per (m/s^2)^2
  double torso = 0.1;        ///< torso angular acceleration, per (rad/s^2)^2
  double eps_udot = 1e-4;    ///< joint accelerations, per (rad/s^2)^2
  double eps_tau = 1e-6;     ///< joint torques, per (N m)^2
  double d_null_1ps = 10.0;  ///< joint damping the udot regulariser pulls toward, 1/s
  /// Hip-yaw posture row: udot_yaw = -kp q_yaw - kd u_yaw, per (rad/s^2)^2. A
  /// swing leg's twist about its hip-foot line is free of the foot task and
  /// drifts to the joint limit without it; a stance leg's is fixed by the
  /// no-spin row of the foot, which outweighs this by far.
  double yaw_posture = 1.0;
  double kp_yaw_posture_1ps2 = 100.0;
  double kd_yaw_posture_1ps = 20.0;
  /// Regulariser of the planned ground yaw torques of the stance feet, per (N m)^2.
  double eps_tau_z = 1e-6;
};

/// Gains and limits. Units in the names.
struct LowLevelConfig {
  double height_m = stride::tables::kLipmHeight_m;  ///< CoM height above the stance foot
  double kp_height_1ps2 = 100.0;
  double kd_height_1ps = 20.0;
  double kp_torso_Nmprad = 1200.0;  ///< desired moment per rad of torso attitude error
  double kd_torso_Nmsprad = 150.0;
  /// Clamp of the yaw part of the attitude PD's moment. Point feet carry no
  /// yaw torque: the yaw moment comes from opposite shear at the feet (double
  /// support only), at most ~mu/sqrt(2) fz d/2 ~ 27 N m with all the friction.
  /// A yaw error built up in single support (~0.04 rad after a lift-off) would
  /// otherwise ask for 50 N m at the touchdown and make the distribution
  /// infeasible, distorting the CoM force rows for a yaw correction.
  double yaw_moment_limit_Nm = 10.0;
  double kp_torso_accel_1ps2 = 100.0;  ///< torso angular-acceleration target of the DBFC row
  double kd_torso_accel_1ps = 20.0;
  double ki_swing_1ps = 1.0;          ///< eq. 41 integrator gain
  double swing_int_limit_mps2 = 5.0;  ///< clamp of the integrator state
  /// A foot becomes a swing foot only when the high level lifts it
  /// (LowLevelCommand::lift); a foot whose sensor loses the load without
  /// having been lifted (a side push unloading it while standing, a bounce at
  /// touchdown) is still planned as a contact, so its leg keeps pressing it
  /// down instead of hovering it as a swing foot with the command's (usually
  /// zero) swing acceleration. false: the estimator's contact alone decides.
  bool hold_unlifted_feet = true;
  /// Friction and CoP limits of a held foot (sensor below contact_off) as a
  /// fraction of the normal ones: it may carry load but little shear, so the
  /// plan does not drag it.
  double held_limit_scale = 0.1;
  /// Single support, stance wrench clamped onto the CoP limits: the horizontal
  /// force moves this fraction of the way from the demanded one to the one
  /// whose moment about the CoM, with the clamped foot torque, is the attitude
  /// PD's (0 = keep the demanded force, 1 = attitude first). With a point foot
  /// the torso is held upright only by the ankle torque: a horizontal force
  /// beyond the CoP limit is paid for in angular momentum, i.e. the torso
  /// rotates (a 14 N s right push early in the left swing rolled it 0.34 rad
  /// in 0.45 s with tau_x at the limit, and the robot fell). 0.5 survived the
  /// most cells of the push sweep at 20 N s (61/80; 0: 52, 1: 56).
  double attitude_priority = 0.5;
  /// Rigid soles: a contact foot's ankle torques are also bounded by the CoP
  /// limits of the load its sensor sees (Estimate::fz_filt_N times
  /// cop_sensed_load_frac), not only of the planned normal force: the plan's
  /// load is the model's (payload, mass errors, a lagging servo make the real
  /// one differ), and a sole whose torque exceeds its real load times the lever
  /// arm turns about its edge. In double support the distribution meets the
  /// bound by moving load between the feet; off: planned loads only.
  bool cop_sensed_load = false;
  double cop_sensed_load_frac = 1.0;  ///< the fraction of the sensed load the bound uses
  /// Real ankles (a rigid foot on a roll-then-pitch universal joint): a contact
  /// foot's drive torques are the planned ground moment (x, y and the planned
  /// yaw friction) projected on the joint's axes at the reported ankle angles
  /// (LowLevelCommand::ankle_q_rad) and the shank's orientation, instead of
  /// its Ground x and y. With the shank pitched by theta over the foot, the
  /// Ground-x torque a roll drive gives grows as 1/cos(theta) and takes in the
  /// yaw torque (the cross's constraint carries the rest): the sole's CoP then
  /// leaves the planned one. off: a point foot (the drives' torques are the
  /// ground moment's x and y, exact for the ideal plant).
  bool ankle_joint_axes = false;
  /// A contact foot's ankle drive torques (with ankle_joint_axes those on the
  /// joint axes, else the ground moment's Ground x and y) within the drives'
  /// ratings: rows of the distribution (the moment a drive cannot give moves
  /// to the other foot), the stance torques scaled into them in single support,
  /// and the output clamped at them. off: only kFootTorqueLimit_Nm clamps.
  bool ankle_drive_bound = false;
  double foot_roll_tau_max_Nm = 60.0;    ///< the roll drive's rating (the shipped joints' foot_roll)
  double foot_pitch_tau_max_Nm = 100.0;  ///< the pitch drive's rating (the shipped joints' foot_pitch)
  /// Real ankles (a rigid foot on roll and pitch drives): a foot off contact
  /// has its ankle drives PD-held so the sole stays level in Ground, the
  /// targets following from the shank's orientation; off: those drives get 0
  /// (a point foot's ground moment, which is none off contact).
  bool swing_ankle_hold = false;
  double swing_ankle_kp_Nm_per_rad =
      5.0;  ///< a 2 kg foot at 400 Hz with a period of delay: 20 and more oscillate
  double swing_ankle_kd_Nms_per_rad = 0.1;
  double swing_ankle_tau_max_Nm = 20.0;  ///< |tau| of a held swing ankle, <= kFootTorqueLimit_Nm
  DbfcWeights weights{};
  ForceDistributionConfig distribution{};
};

/// What the high level asks for this cycle (Ground frame).
struct LowLevelCommand {
  double cddot_x_des_mps2 = 0.0;
  double cddot_y_des_mps2 = 0.0;
  model::Vec3 pddot_swing_des_W_mps2 = model::Vec3::Zero();  ///< used in single support
  double torso_yaw_des_rad = 0.0;
  /// Feet the high level wants off the ground (lift-off at the end of double
  /// support): treated as swing feet even while their sensors still see load.
  /// A foot lifted once stays a swing foot (after lift goes false) until its
  /// sensor sees load again; a foot never lifted is held as a contact
  /// (LowLevelConfig::hold_unlifted_feet).
  std::array<bool, 2> lift{false, false};
  /// Scales LowLevelConfig::attitude_priority this cycle (0..1): the high level
  /// schedules it with the gait (the walk controller turns it off on the fast
  /// tables, whose quicker cadence it destabilised).
  double attitude_priority_scale = 1.0;
  /// Reported ankle drive angles and rates (roll, pitch of the left, then the
  /// right foot: Measurements::joint_pos_rad / joint_vel_radps [8..11]); used
  /// by LowLevelConfig::swing_ankle_hold and ankle_joint_axes only.
  std::array<double, 4> ankle_q_rad{};
  std::array<double, 4> ankle_qd_radps{};
};

/// The result of one step, with diagnostics.
struct LowLevelOutput {
  std::array<double, model::kNumActuators> tau_Nm{};  ///< robot_indices.h actuator order
  std::array<FootWrench, 2> wrench{};                 ///< planned contact wrenches (zero off contact)
  VecU udot_planned = VecU::Zero();                   ///< DBFC's accelerations
  model::Vec3 f_des_W_N = model::Vec3::Zero();
  model::Vec3 n_des_com_W_Nm = model::Vec3::Zero();
  model::Vec3 swing_int_mps2 = model::Vec3::Zero();  ///< eq. 41 state
  double base_residual_N = 0.0;                      ///< |base rows of the dynamics| at the solution
  std::array<bool, 2> contact{};                     ///< the contact set planned with ([0] left)
  std::array<bool, 2> held{};                        ///< planned as contact although the sensor sees no load
  bool force_infeasible = false;                     ///< wrench demand clamped / distribution infeasible
  bool torque_saturated = false;                     ///< a joint torque hit its limit
  bool yaw_slip_risk = false;  ///< a planned foot yaw torque exceeds the torsional friction mu_r fz
};

/// The controller. Immutable configuration, small state (integrator).
class LowLevelController {
 public:
  LowLevelController(const model::Model& model, const LowLevelConfig& config = {}) noexcept;
  /// Clears the integrator. Real-time safe.
  void reset() noexcept;
  /// One cycle. data must hold forward_kinematics at est.q, est.u (the
  /// estimator's data()); M and h are computed here. dt_s is the control
  /// period. Returns kOk, kInfeasible (wrench demand not met; nearest
  /// feasible used), kOutOfRange (torques saturated), or kNonFinite (zero
  /// torques). Real-time safe.
  [[nodiscard]] Status step(const estimation::Estimate& est, model::Data& data, const LowLevelCommand& cmd,
                            double dt_s, LowLevelOutput& out) noexcept;

  [[nodiscard]] const LowLevelConfig& config() const noexcept { return config_; }

 private:
  const model::Model& model_;
  LowLevelConfig config_;
  model::Vec3 swing_int_ = model::Vec3::Zero();
  model::Vec3 prev_swing_v_ = model::Vec3::Zero();
  model::Vec3 prev_swing_des_ = model::Vec3::Zero();
  int last_transitions_ = -1;
  bool have_prev_ = false;
  std::array<double, 4> ankle_des_prev_rad_{};  ///< last cycle's level-sole ankle targets
  std::array<bool, 2> ankle_des_valid_{false, false};
  std::array<bool, 2> lifted_{false, false};  ///< lifted by the high level, not yet loaded again
  std::array<double, 2> tau_z_prev_Nm_{};     ///< last cycle's planned ground yaw torques (0 off contact)
};

/// DBFC alone (step 3), for tests and benchmarks: given the kinematics with M
/// and h computed, the contact flags, the wrenches and the desired swing and
/// torso accelerations, fills udot and the 8 joint torques (unclamped).
/// Returns the base-row residual (N). Real-time safe.
double dbfc_solve(const model::Model& model, const model::Data& data, const DbfcWeights& w,
                  const std::array<bool, 2>& contact, const std::array<FootWrench, 2>& wrench,
                  const model::Vec3& pddot_swing_W, const model::Vec3& alpha_torso_W, VecU& udot,
                  Eigen::Matrix<double, model::kNumLegJoints, 1>& tau_j) noexcept;

/// Generalized force of the contact wrenches: sum_i Jp_i^T f_i + Jw_i^T tau_i.
[[nodiscard]] VecU contact_generalized_force(const model::Data& data, const std::array<bool, 2>& contact,
                                             const std::array<FootWrench, 2>& wrench) noexcept;

}  // namespace stride::core::lowlevel
