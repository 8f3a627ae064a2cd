#pragma once
/// @file
/// CoreWalkController: walk mode over the core's real chain (paper IV, DESIGN.md 2-5):
///   StateEstimator -> gait state (phase, stance foot, heading frame) ->
///   ICS Coordinator (touchdown time and place, CoM and swing-foot accelerations) ->
///   LowLevelController (CoM height / torso PD, force distribution, DBFC, lift) -> 12 torques.
///
/// Gait state. The controller keeps its own phase and stance foot, because the
/// transitions are decisions, not sensor events:
///  - double support -> single support when the coordinator's t_t* is due
///    (transition_due): the trailing foot is lifted (LowLevelCommand::lift)
///    while its sensor may still see load; unless the single-support search
///    of that same cycle plans a swing shorter than min_planned_swing_s (it
///    would put the foot straight back): then double support goes on;
///  - single support -> double support when the swing foot's contact is sensed
///    (the estimator's hysteresis) after at least min_swing_s, once it has been
///    off the ground. A swing that the coordinator says is due but that has not
///    touched down keeps the coordinator's (terminal) swing command, plus a
///    bounded downward push so the foot finds the ground.
/// The coordinator works in a heading frame (x along the walking direction,
/// latched when walk mode is entered) with the origin at the stance foot; the
/// coronal mirror is the coordinator's own business. Outputs are rotated back
/// to Ground for the low level.
///
/// Stop. request_stop() ramps the commanded speed to 0 (the nearest sagittal
/// table); once the robot is in double support, slower than stop_speed_mps,
/// stopped() is true and the cycle returns to stand.
///
/// Construct off the RT thread; enter() and step() are RT-safe (no heap, no
/// system calls: everything lives in this object).

#include <cstdint>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/model/dynamics.h"
#include "stride/core/policy/coordinator.h"
#include "stride/firmware/controllers.h"

namespace stride::firmware {

/// One cycle's view of the gait, for logs and experiments.
struct WalkTelemetry {
  stride::core::policy::Phase phase = stride::core::policy::Phase::kDoubleSupport;
  stride::core::policy::Side stance = stride::core::policy::Side::kLeft;
  double time_in_phase_s = 0.0;
  double v_cmd_mps = 0.0;   ///< the ramped commanded speed
  int sagittal_index = 0;   ///< the table set in use
  int steps = 0;            ///< touchdowns since enter()
  int aborted_swings = 0;     ///< swings given up before clearing the ground (abort_unclear_swing)
  int deferred_liftoffs = 0;  ///< lift-offs not started (planned swing shorter than min_planned_swing_s)
  int reach_liftoffs = 0;     ///< lift-offs forced by the trailing knee (WalkConfig::liftoff_knee_rad)
  stride::core::policy::CoordinatorOutputs out{};
};

class CoreWalkController final : public ModeController {
 public:
  /// coordinator: built, must outlive this object. Not RT-safe.
  explicit CoreWalkController(const stride::core::policy::Coordinator* coordinator, const WalkConfig& config = {});
  const char* name() const noexcept override { return "walk: estimator + ICS coordinator + low level (core)"; }
  bool is_adapter() const noexcept override { return false; }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override;
  stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override;
  void request_stop() noexcept override { stopping_ = true; }
  [[nodiscard]] bool stopped() const noexcept override { return stopped_; }
  /// A dry step on a copy of this controller (preallocated at construction, no
  /// heap here): the estimator, coordinator and low level read what the next
  /// step will read, so that it finds them in the caches. This object is untouched.
  void warm(const ControlContext& next) noexcept override;

  [[nodiscard]] const WalkTelemetry& telemetry() const noexcept { return tel_; }
  [[nodiscard]] const stride::core::estimation::Estimate& estimate() const noexcept { return est_.estimate(); }
  [[nodiscard]] const stride::core::lowlevel::LowLevelOutput& lowlevel_output() const noexcept { return ll_out_; }

 private:
  /// Storage for warm()'s copy (allocated by the constructor). Copying a
  /// controller gives an empty one, so the copy has no copy of its own.
  struct DryCopy {
    DryCopy() = default;
    DryCopy(const DryCopy&) noexcept {}
    DryCopy& operator=(const DryCopy&) = delete;
    ~DryCopy();
    void* storage = nullptr;            ///< sizeof(CoreWalkController) bytes, or nullptr
    CoreWalkController* live = nullptr;  ///< the copy constructed in `storage`, if any
  };

  void convert(const ControlContext& ctx) noexcept;
  void liftoff(double t_s) noexcept;
  void touchdown(double t_s) noexcept;

  const stride::core::policy::Coordinator* coord_;
  WalkConfig cfg_;
  stride::core::model::Model model_{};
  stride::core::estimation::StateEstimator est_;
  stride::core::lowlevel::LowLevelController ll_;
  stride::core::estimation::Measurements em_{};
  stride::core::lowlevel::LowLevelOutput ll_out_{};
  stride::core::policy::CoordinatorWorkspace ws_{};
  stride::core::policy::CoordinatorOutputs dbl_out_{};  ///< a lift-off cycle's double-support outputs
  WalkTelemetry tel_{};
  double heading_rad_ = 0.0;
  double phase_start_s_ = 0.0;
  double max_swing_height_m_ = 0.0;
  bool td_latched_ = false;           ///< x_td held (WalkConfig::latch_touchdown_x_s)
  double td_x_m_ = 0.0;               ///< the held x_td (heading frame, relative to the stance foot)
  double td_t_s_ = 0.0;               ///< the touchdown time when it was latched
  bool ready_ = false;
  bool stopping_ = false;
  bool stopped_ = false;
  DryCopy dry_;  ///< last: warm()'s scratch copy
};

}  // namespace stride::firmware
