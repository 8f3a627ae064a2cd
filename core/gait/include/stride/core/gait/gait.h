#pragma once
/// @file
/// The gait state machine of walk mode: phase, stance foot and heading frame, the
/// lift-off and touchdown decisions, the commanded-speed ramp and the stop. Each
/// cycle it turns the state estimate into the step planner's inputs, takes the
/// planner's decision and gives the low level's command.
///
/// Shape (STYLE.md, model/workspace): an immutable GaitConfig, a GaitState (what
/// persists between cycles, telemetry included), a GaitWorkspace (scratch), and
///   Status gait_step(config, estimate, inputs, planner, state, workspace, command)
/// once per control cycle. The transitions are decisions, not sensor events:
///  - double support -> single support when the planner's lift-off is due
///    (transition_due), or when the trailing knee is straighter than
///    liftoff_knee_rad, after min_double_support_s; not while stopped. The
///    trailing foot is lifted (LowLevelCommand::lift) while its sensor may still
///    see load. The lift-off is deferred (double support goes on, with the
///    double-support pass's command) when the single-support plan of that same
///    cycle would end the swing sooner than min_planned_swing_s;
///  - single support -> double support (touchdown; the swing foot becomes the
///    stance foot) when the swing foot's contact is sensed after min_swing_s, once
///    it has risen min_clearance_m;
///  - single support -> double support on the same stance foot (an aborted swing,
///    abort_unclear_swing) when the swing foot never cleared the ground, carries
///    load, and the last plan put its touchdown sooner than min_planned_swing_s;
///  - a swing longer than max_swing_s, or a double support longer than
///    max_double_support_s while not stopping, is a fault (kInfeasible).
/// At most one transition per cycle; the cycle's command is computed in the new
/// phase (two planner passes at most).
///
/// Frames. The planner works in a heading frame (x along the walking direction,
/// the torso yaw latched by gait_reset) with its origin at the stance foot; its
/// accelerations are rotated back to Ground for the low level.
///
/// RT contract: gait_reset and gait_step are noexcept, use no heap, no OS calls,
/// and bounded work (two planner calls per cycle at most).

#include <cstdint>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/gait/gait_config.h"
#include "stride/core/gait/step_planner.h"
#include "stride/core/legs.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/status.h"

namespace stride::core::gait {

/// One cycle's view of the gait, for logs and experiments.
struct GaitTelemetry {
  Phase phase = Phase::kDoubleSupport;
  Side stance = Side::kLeft;  ///< stance foot (double support: the next stance foot)
  double time_in_phase_s = 0.0;
  double v_cmd_mps = 0.0;     ///< the ramped commanded speed
  int sagittal_index = 0;     ///< the planner's table set in use
  int steps = 0;              ///< touchdowns since gait_reset
  int aborted_swings = 0;     ///< swings given up before clearing the ground (abort_unclear_swing)
  int deferred_liftoffs = 0;  ///< lift-offs not started (planned swing shorter than min_planned_swing_s)
  int reach_liftoffs = 0;     ///< lift-offs forced by the trailing knee (liftoff_knee_rad)
  policy::CoordinatorOutputs out{};  ///< the planner's decision this cycle (final, as planned)
};

/// What persists between cycles.
struct GaitState {
  GaitTelemetry telemetry{};        ///< phase, stance, commanded speed, counters, last plan
  double heading_rad = 0.0;         ///< yaw of the heading frame (latched by gait_reset)
  double phase_start_s = 0.0;       ///< time of the last transition
  double max_swing_height_m = 0.0;  ///< this swing's highest swing-foot z so far
  bool x_td_latched = false;        ///< the planner holds x_td (latch_touchdown_x_s)
  double x_td_latched_m = 0.0;      ///< the held x_td (heading frame, relative to the stance foot)
  double t_td_latched_s = 0.0;      ///< the held touchdown time (the inputs' clock)
  bool stop_requested = false;      ///< ramp to 0 and stop in double support
  bool stopped = false;             ///< the stop is complete (double support, slow)
  /// The swing accelerations commanded in the last cycles (Ground, newest at
  /// swing_cmd_head - 1), for the lag prediction (GaitConfig::swing_lag_s);
  /// zero before this swing's lift-off.
  double swing_cmd_mps2[kMaxSwingLagCycles][3]{};
  int swing_cmd_head = 0;
};

/// Per-cycle scratch (fixed size).
struct GaitWorkspace {
  policy::CoordinatorOutputs double_support_out{};  ///< a lift-off cycle's double-support plan
};

/// One cycle's inputs besides the estimate.
struct GaitInputs {
  double t_s = 0.0;        ///< time of the measurements (monotonic), s
  double dt_s = 0.0;       ///< control period, s
  double v_des_mps = 0.0;  ///< the operator's commanded speed
};

/// Starts the gait from standing at time t_s: double support, the next stance foot
/// the one nearer the CoM laterally (so the first swing unloads the lighter leg),
/// heading = the estimate's. Clears the counters and the stop. RT-safe.
void gait_reset(const estimation::Estimate& e, double t_s, GaitState& state) noexcept;

/// One cycle: the ramp, the transitions, the planner (at most twice), the
/// low-level command. Returns kOk; kInfeasible (a phase lasted too long); or the
/// planner's status when it is neither kOk nor kOutOfRange (cmd is then not
/// written). RT-safe.
[[nodiscard]] Status gait_step(const GaitConfig& cfg, const estimation::Estimate& e, const GaitInputs& in,
                               StepPlanner& planner, GaitState& state, GaitWorkspace& ws,
                               lowlevel::LowLevelCommand& cmd) noexcept;

}  // namespace stride::core::gait
