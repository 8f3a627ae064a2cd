#pragma once
/// @file
/// IcsPlanner: the ICS coordinator (core/policy) as the gait's step planner. It owns
/// the coordinator's per-cycle workspace and passes the coordinator's outputs on as
/// they are: the coordinator's decision is final (the x_td latch is its input).
/// RT contract: plan() is Coordinator::step (no heap, no exceptions, bounded).

#include "stride/core/gait/step_planner.h"
#include "stride/core/policy/coordinator.h"

namespace stride::core::gait {

class IcsPlanner final : public StepPlanner {
 public:
  /// coordinator: built, must outlive this object; nullptr: never ready. Not RT
  /// (the workspace is large: construct off the RT thread's stack).
  explicit IcsPlanner(const policy::Coordinator* coordinator) noexcept : coord_(coordinator) {}

  [[nodiscard]] Status plan(const StepPlanInputs& in, policy::CoordinatorOutputs& out) noexcept override {
    return coord_->step(in.state, ws_, out);
  }
  [[nodiscard]] bool ready() const noexcept override { return coord_ != nullptr && coord_->ready(); }
  [[nodiscard]] int sagittal_index_for(double v_des_mps) const noexcept override {
    return coord_->sagittal_index_for(v_des_mps);
  }
  [[nodiscard]] const policy::Coordinator* coordinator() const noexcept { return coord_; }

 private:
  const policy::Coordinator* coord_;
  policy::CoordinatorWorkspace ws_{};
};

}  // namespace stride::core::gait
