#pragma once
/// @file
/// The seam between the gait state machine (core/gait) and the planner that decides
/// the next touchdown: the ICS coordinator (core/policy) or the DCM step-timing
/// adaptation planner (core/dcm). Both see the same inputs and give their decision in
/// the coordinator's output form, so the gait, the estimator and the low level are
/// the same whichever planner runs.
///
/// The ICS-only inputs. The gait fills state.max_step_ahead_of_com_m (the reach
/// bound) and the x_td latch inputs (state.latch_x_td_below_s and the held place,
/// GaitConfig::latch_touchdown_x_s) for every planner; they are requests a planner
/// may honour, not constraints the gait enforces. The gait holds a touchdown place
/// only while the planner reports one held (out.x_td_latched) and never changes the
/// planner's swing. A planner that re-plans its own swing to its own place every
/// cycle (the DCM planner) ignores both and never sets x_td_latched, so with it
/// the latch is off whatever latch_touchdown_x_s says.
///
/// Frames (as core/policy/coordinator.h): heading frame, origin at the stance foot
/// (double support: the next stance foot), y world-side.
/// RT contract: plan() is called once per control cycle on the RT thread: no heap, no
/// exceptions, no locks, bounded work.

#include "stride/core/policy/coordinator.h"
#include "stride/core/status.h"

namespace stride::core::gait {

/// One cycle's inputs to a step planner.
struct StepPlanInputs {
  /// The state in the coordinator's form: phase, stance side, CoM and swing foot
  /// relative to the stance foot, time in phase (double support), reach bound.
  policy::CoordinatorInputs state{};
  /// The commanded forward speed after the gait's ramp [m/s] (state.sagittal_index is
  /// the ICS table nearest to it).
  double v_des_mps = 0.0;
  /// Time since the current phase began [s] (single support: since lift-off; double
  /// support: since touchdown). Always valid (>= 0).
  double time_in_phase_s = 0.0;
  /// The gait is stopping (GaitState::stop_requested): v_des_mps is 0 and the gait
  /// lifts off no more once the robot is slow in double support. A planner may hold
  /// the double support to bring the robot to rest there.
  bool stop_requested = false;
};

/// A step planner: each cycle, the time and place of the next transition and the CoM
/// and swing-foot accelerations that go with it.
class StepPlanner {
 public:
  virtual ~StepPlanner() = default;
  /// One cycle. Fills out (status, phase, cddot_des_mps2, pddot_swing_des_mps2,
  /// tau_x_Nm, tau_y_Nm, t_decision_s, x_td_m, y_td_m, transition_due at least) and
  /// returns out.status. A non-finite result must come back as kNonFinite with the
  /// zero-acceleration safe command. RT-safe.
  [[nodiscard]] virtual Status plan(const StepPlanInputs& in, policy::CoordinatorOutputs& out) noexcept = 0;
  /// Called by the gait at every phase change (lift-off, touchdown, aborted swing), so
  /// a planner can reset per-step state. RT-safe.
  virtual void on_phase_change(policy::Phase new_phase, policy::Side new_stance) noexcept {
    (void)new_phase;
    (void)new_stance;
  }
  /// False until the planner can plan (e.g. its tables are built): the gait
  /// does not start. RT-safe.
  [[nodiscard]] virtual bool ready() const noexcept { return true; }
  /// The table set (StepPlanInputs::state.sagittal_index) for a commanded speed;
  /// 0 for a planner without speed-indexed tables. RT-safe.
  [[nodiscard]] virtual int sagittal_index_for(double v_des_mps) const noexcept {
    (void)v_des_mps;
    return 0;
  }
};

}  // namespace stride::core::gait
