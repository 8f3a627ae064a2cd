#pragma once
/// @file
/// GaitConfig: the gait state machine's tunables (gait.h), immutable after start.
/// The firmware reads them from its configuration's "walk" object
/// (firmware/README.md). Plain data, no dependencies: real-time safe.

namespace stride::core::gait {

/// Tunables of the gait (firmware configuration: the "walk" object). Units in the names.
struct GaitConfig {
  double min_double_support_s = 0.02;  ///< no lift-off sooner after touchdown
  double min_swing_s = 0.12;           ///< no touchdown sooner after lift-off
  /// A lift-off is not started while the planner's single-support plan (made in
  /// that cycle) puts the touchdown sooner than this (s); 0 = off.
  double min_planned_swing_s = 0.12;
  /// A swing whose foot never cleared min_clearance_m and still carries load is
  /// given up (back to double support, same stance foot) once the planner puts
  /// its touchdown sooner than min_planned_swing_s.
  bool abort_unclear_swing = true;
  /// Once the planned touchdown is closer than this (s), the planner holds x_td
  /// and drives the swing foot's x to it (CoordinatorInputs::latch_x_td_below_s); 0 = off.
  /// A request to the planner: only the ICS coordinator honours it (step_planner.h).
  double latch_touchdown_x_s = 0.045;
  /// Double support: lift the trailing foot off (whatever the planner says) once
  /// its knee is straighter than this (rad); 0 = off. The double-support plan does
  /// not see the leg's reach.
  double liftoff_knee_rad = 0.3;
  /// The low level's attitude priority (LowLevelCommand::attitude_priority_scale 1),
  /// at every speed; false = off (0).
  bool attitude_priority = true;
  /// Single support: touchdown places are searched only up to this far ahead of
  /// the CoM's predicted place (CoordinatorInputs::max_step_ahead_of_com_m; m;
  /// 0 = off), at every speed. Honoured by the ICS coordinator only (step_planner.h).
  double max_step_ahead_of_com_m = 0.24;
  /// Single support: the coordinator searches x_td only up to the swing foot's x plus
  /// this mean speed times the time to touchdown (CoordinatorInputs::max_swing_speed_mps;
  /// m/s; 0 = off), at every speed. Honoured by the ICS coordinator only.
  double max_swing_speed_mps = 0.0;
  double min_clearance_m = 0.01;      ///< the swing foot must have risen this high before a touchdown counts
  double max_swing_s = 1.0;           ///< a swing longer than this is a controller fault
  double max_double_support_s = 1.0;  ///< so is a double support longer than this while walking
  /// Downward swing acceleration (m/s^2) once touchdown is overdue (the planner's is due
  /// or the held touchdown time has passed) and the foot has no contact: added to the
  /// plan's above the stance foot's height, instead of it at or below (README.md).
  double seek_ground_mps2 = 12.0;
  double stop_speed_mps = 0.08;  ///< |CoM velocity| under which a stopping robot counts as stopped
  /// Rate of the commanded speed ramp (start, set v_des, stop), m/s^2; 0 = the
  /// operator's v_des at once (the sagittal table switches instantly).
  double v_des_ramp_mps2 = 0.0;
  /// The drives' lag from a torque command to its effect (s; 0 = off): the swing
  /// foot's position and velocity the planner sees are predicted this far ahead
  /// with the swing accelerations commanded over it (a pure-delay model, rounded
  /// to whole cycles, at most kMaxSwingLagCycles): those commands are issued but
  /// not yet in the estimate, and the planner's swing gains are far above what a
  /// lagged drive follows without the prediction.
  double swing_lag_s = 0.0;
};

/// The longest swing_lag_s in control cycles.
inline constexpr int kMaxSwingLagCycles = 16;

}  // namespace stride::core::gait
