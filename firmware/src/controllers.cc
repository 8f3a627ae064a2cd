#include "stride/firmware/controllers.h"

#include <cmath>

namespace stride::firmware {

using stride::core::Status;

void SafeStopController::configure(const FirmwareConfig& cfg) noexcept {
  ramp_s_ = cfg.safe_stop_ramp_s;
  node_of_joint_.fill(-1);
  for (std::size_t k = 0; k < cfg.nodes.size(); ++k) {
    if (cfg.nodes[k].kind == NodeKind::kJoint) {
      node_of_joint_[cfg.nodes[k].index] = static_cast<int>(k);
      deadline_ns_[cfg.nodes[k].index] = cfg.nodes[k].deadline_ns;
    }
  }
  for (int j = 0; j < kNumJoints; ++j) kd_[j] = cfg.joints[j].safe_kd_Nms_per_rad;
}

void SafeStopController::enter(const ControlContext& ctx, const Torques& tau_last) noexcept {
  t_enter_ns_ = ctx.t_ns;
  scale_ = 1.0;
  for (int j = 0; j < kNumJoints; ++j) tau_trip_[j] = std::isfinite(tau_last[j]) ? tau_last[j] : 0.0;
}

Status SafeStopController::step(const ControlContext& ctx, Torques& tau_out) noexcept {
  const double t_s = static_cast<double>(ctx.t_ns - t_enter_ns_) * 1e-9;
  scale_ = ramp_s_ > 0.0 ? 1.0 - t_s / ramp_s_ : 0.0;
  if (scale_ < 0.0) scale_ = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    double damping = 0.0;
    const int n = node_of_joint_[j];
    if (n >= 0) {
      const auto& h = ctx.m->nodes[n];
      const bool fresh = h.seen && (ctx.t_ns - h.last_rx_ns) <= deadline_ns_[j];
      const double qd = ctx.m->qd_radps[j];
      if (fresh && std::isfinite(qd)) damping = -kd_[j] * qd;
    }
    tau_out[j] = scale_ * (tau_trip_[j] + damping);
  }
  return Status::kOk;
}

PostureHoldAdapter::PostureHoldAdapter(const FirmwareConfig& cfg, const char* name) noexcept : name_(name) {
  for (int j = 0; j < kNumJoints; ++j) {
    kp_[j] = cfg.joints[j].stand_kp_Nm_per_rad;
    kd_[j] = cfg.joints[j].stand_kd_Nms_per_rad;
  }
}

void PostureHoldAdapter::enter(const ControlContext& ctx, const Torques&) noexcept { q_hold_ = ctx.m->q_rad; }

Status PostureHoldAdapter::step(const ControlContext& ctx, Torques& tau_out) noexcept {
  for (int j = 0; j < kNumJoints; ++j)
    tau_out[j] = kp_[j] * (q_hold_[j] - ctx.m->q_rad[j]) - kd_[j] * ctx.m->qd_radps[j];
  return Status::kOk;
}

}  // namespace stride::firmware
