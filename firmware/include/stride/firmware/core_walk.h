#pragma once
/// @file
/// CoreWalkController: walk mode over the core's real chain (paper IV, DESIGN.md 2-5):
///   StateEstimator -> gait (core/gait: phase, stance foot, heading frame, the
///   transitions, the speed ramp, the stop) with its step planner, the ICS
///   coordinator (IcsPlanner) or the DCM planner (core/dcm), chosen by
///   WalkConfig::planner -> LowLevelController (CoM height / torso PD, force
///   distribution, DBFC, lift) -> 12 torques.
/// This class is the adapter: firmware measurements in, torques out, plus warm().
/// Every gait decision is core/gait's (gait.h).
///
/// Stop. request_stop() ramps the commanded speed to 0; once the robot is in
/// double support and slower than stop_speed_mps, stopped() is true and the
/// cycle returns to stand.
///
/// Construct off the RT thread; enter() and step() are RT-safe (no heap, no
/// system calls: everything lives in this object).

#include <cstdint>

#include "stride/core/dcm/dcm_planner.h"
#include "stride/core/estimation/state_estimator.h"
#include "stride/core/gait/gait.h"
#include "stride/core/gait/ics_planner.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/model/dynamics.h"
#include "stride/core/policy/coordinator.h"
#include "stride/firmware/controllers.h"

namespace stride::firmware {

/// One cycle's view of the gait, for logs and experiments.
using WalkTelemetry = stride::core::gait::GaitTelemetry;

class CoreWalkController final : public ModeController {
 public:
  /// coordinator: built, must outlive this object (needed only with the ICS
  /// planner; may be nullptr with the DCM one). Not RT-safe.
  explicit CoreWalkController(const stride::core::policy::Coordinator* coordinator,
                              const WalkConfig& config = {}, const EstimatorConfig& estimator = {},
                              const LowLevelConfig& lowlevel = {});
  const char* name() const noexcept override {
    return cfg_.planner == WalkPlanner::kDcm ? "walk: estimator + DCM planner + low level (core)"
                                             : "walk: estimator + ICS coordinator + low level (core)";
  }
  bool is_adapter() const noexcept override { return false; }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override;
  stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override;
  void request_stop() noexcept override { gait_.stop_requested = true; }
  [[nodiscard]] bool stopped() const noexcept override { return gait_.stopped; }
  /// A dry step on a copy of this controller (preallocated at construction, no
  /// heap here): the estimator, coordinator and low level read what the next
  /// step will read, so that it finds them in the caches. This object is untouched.
  void warm(const ControlContext& next) noexcept override;

  [[nodiscard]] const WalkTelemetry& telemetry() const noexcept { return gait_.telemetry; }
  [[nodiscard]] const stride::core::estimation::Estimate& estimate() const noexcept {
    return est_.estimate();
  }
  [[nodiscard]] const stride::core::lowlevel::LowLevelOutput& lowlevel_output() const noexcept {
    return ll_out_;
  }

 private:
  /// Storage for warm()'s copy (allocated by the constructor). Copying a
  /// controller gives an empty one, so the copy has no copy of its own.
  struct DryCopy {
    DryCopy() = default;
    DryCopy(const DryCopy&) noexcept {}
    DryCopy& operator=(const DryCopy&) = delete;
    ~DryCopy();
    void* storage = nullptr;             ///< sizeof(CoreWalkController) bytes, or nullptr
    CoreWalkController* live = nullptr;  ///< the copy constructed in `storage`, if any
  };

  void convert(const ControlContext& ctx) noexcept;
  /// The configured planner (chosen per call, so that warm()'s copy uses its own).
  stride::core::gait::StepPlanner& planner() noexcept;

  WalkConfig cfg_;
  stride::core::gait::IcsPlanner ics_;
  stride::core::dcm::DcmPlanner dcm_;
  stride::core::model::Model model_{};
  stride::core::estimation::StateEstimator est_;
  stride::core::lowlevel::LowLevelController ll_;
  stride::core::estimation::Measurements em_{};
  stride::core::lowlevel::LowLevelOutput ll_out_{};
  stride::core::gait::GaitState gait_{};
  stride::core::gait::GaitWorkspace gait_ws_{};
  bool ready_ = false;
  DryCopy dry_;  ///< last: warm()'s scratch copy
};

}  // namespace stride::firmware
