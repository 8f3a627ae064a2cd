#pragma once
/// @file
/// CoreStandController: stand mode over the core's real chain -
/// StateEstimator (core/estimation) -> standing balance (core/policy's
/// StandingController from the two 2-D policies when their tables are given;
/// otherwise an adapter: a PD of the CoM toward the midpoint of the feet,
/// cddot = -kp c - kd cdot) -> LowLevelController (core/lowlevel: CoM
/// height and torso PD, force distribution, DBFC, torque limits) -> 12 torques.
/// name() says which standing policy is in use.
///
/// Construct and configure off the RT thread; enter() and step() are RT-safe
/// (no heap, no system calls: everything is preallocated in this object).

#include <memory>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/model/dynamics.h"
#include "stride/core/policy/standing.h"
#include "stride/firmware/controllers.h"

namespace stride::firmware {

class CoreStandController final : public ModeController {
 public:
  /// standing: a built StandingController, or nullptr for the PD adapter. Not RT-safe.
  explicit CoreStandController(const stride::core::policy::StandingController* standing = nullptr,
                               const EstimatorConfig& estimator = {}, const LowLevelConfig& lowlevel = {});
  const char* name() const noexcept override {
    return standing_ != nullptr
               ? "stand: estimator + standing policies + low level (core)"
               : "stand: estimator + low level (core) with a CoM-PD ADAPTER for the standing policies";
  }
  bool is_adapter() const noexcept override { return standing_ == nullptr; }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override;
  stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override;

  [[nodiscard]] const stride::core::estimation::Estimate& estimate() const noexcept {
    return est_.estimate();
  }
  [[nodiscard]] const stride::core::lowlevel::LowLevelOutput& lowlevel_output() const noexcept {
    return ll_out_;
  }

  double kp_com_1ps2 = 20.0;  ///< the PD adapter's gains
  double kd_com_1ps = 9.0;

 private:
  void convert(const ControlContext& ctx) noexcept;
  stride::core::model::Model model_{};
  stride::core::estimation::StateEstimator est_;
  stride::core::lowlevel::LowLevelController ll_;
  const stride::core::policy::StandingController* standing_;
  stride::core::estimation::Measurements em_{};
  stride::core::lowlevel::LowLevelOutput ll_out_{};
  double yaw_des_rad_ = 0.0;
  bool ready_ = false;
};

}  // namespace stride::firmware
