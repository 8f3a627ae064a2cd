#include "stride/firmware/core_walk.h"

#include "stride/firmware/core_measurements.h"

#include <new>

namespace stride::firmware {

using stride::core::Status;
namespace cp = stride::core::policy;
namespace cg = stride::core::gait;

CoreWalkController::CoreWalkController(const cp::Coordinator* coordinator, const WalkConfig& config,
                                       const EstimatorConfig& estimator, const LowLevelConfig& lowlevel)
    : cfg_(config), ics_(coordinator), dcm_(config.dcm), est_(model_, estimator), ll_(model_, lowlevel) {
  dry_.storage = ::operator new (sizeof(CoreWalkController), std::align_val_t{alignof(CoreWalkController)});
}

CoreWalkController::DryCopy::~DryCopy() {
  if (live != nullptr) live->~CoreWalkController();
  if (storage != nullptr) ::operator delete (storage, std::align_val_t{alignof(CoreWalkController)});
}

void CoreWalkController::warm(const ControlContext& next) noexcept {
  if (!ready_ || dry_.storage == nullptr) return;
  if (dry_.live != nullptr) dry_.live->~CoreWalkController();
  // The copy's estimator and low level refer to this object's model (a const
  // reference copied with them); it lives no longer than this object.
  dry_.live = new (dry_.storage) CoreWalkController(*this);
  Torques scratch{};
  (void)dry_.live->step(next, scratch);
}

cg::StepPlanner& CoreWalkController::planner() noexcept {
  if (cfg_.planner == WalkPlanner::kDcm) return dcm_;
  return ics_;
}

void CoreWalkController::convert(const ControlContext& ctx) noexcept { to_core_measurements(ctx, em_); }

void CoreWalkController::enter(const ControlContext& ctx, const Torques&) noexcept {
  convert(ctx);
  // The DCM planner's per-step memory starts afresh with each walk.
  if (cfg_.planner == WalkPlanner::kDcm) (void)dcm_.configure(cfg_.dcm);
  ready_ = planner().ready() && est_.reset(em_) == Status::kOk;
  ll_.reset();
  if (ready_) {
    cg::gait_reset(est_.estimate(), em_.t_s, gait_);
  } else {
    gait_ = cg::GaitState{};
  }
}

Status CoreWalkController::step(const ControlContext& ctx, Torques& tau_out) noexcept {
  convert(ctx);
  if (!ready_) return Status::kNotReady;
  if (const Status s = est_.update(em_); s != Status::kOk) return s;
  const cg::GaitInputs in{em_.t_s, ctx.dt_s, ctx.v_des_mps};
  stride::core::lowlevel::LowLevelCommand cmd;
  if (const Status s = cg::gait_step(cfg_, est_.estimate(), in, planner(), gait_, gait_ws_, cmd);
      s != Status::kOk)
    return s;
  for (std::size_t a = 0; a < 4; ++a)
    cmd.ankle_q_rad[a] = em_.joint_pos_rad[8 + a], cmd.ankle_qd_radps[a] = em_.joint_vel_radps[8 + a];
  const Status s = ll_.step(est_.estimate(), est_.data(), cmd, ctx.dt_s, ll_out_);
  if (s == Status::kNonFinite) return s;
  tau_out = ll_out_.tau_Nm;
  return Status::kOk;
}

}  // namespace stride::firmware
