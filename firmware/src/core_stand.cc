#include "stride/firmware/core_stand.h"

#include "stride/firmware/core_measurements.h"

#include <cmath>

namespace stride::firmware {

using stride::core::Status;

CoreStandController::CoreStandController(const stride::core::policy::StandingController* standing,
                                         const EstimatorConfig& estimator, const LowLevelConfig& lowlevel)
    : est_(model_, estimator), ll_(model_, lowlevel), standing_(standing) {}

void CoreStandController::convert(const ControlContext& ctx) noexcept { to_core_measurements(ctx, em_); }

void CoreStandController::enter(const ControlContext& ctx, const Torques&) noexcept {
  convert(ctx);
  ready_ = est_.reset(em_) == Status::kOk;
  ll_.reset();
  yaw_des_rad_ = ready_ ? est_.estimate().heading_rad : 0.0;
}

Status CoreStandController::step(const ControlContext& ctx, Torques& tau_out) noexcept {
  convert(ctx);
  if (!ready_) {
    ready_ = est_.reset(em_) == Status::kOk;
    if (!ready_) return Status::kNotReady;
  }
  if (const Status s = est_.update(em_); s != Status::kOk) return s;
  const auto& e = est_.estimate();
  const stride::core::model::Vec3 mid = 0.5 * (e.p_W_foot_m[0] + e.p_W_foot_m[1]);
  const double c[2] = {e.com_W_m.x() - mid.x(), e.com_W_m.y() - mid.y()};
  const double cd[2] = {e.comdot_W_mps.x(), e.comdot_W_mps.y()};
  stride::core::lowlevel::LowLevelCommand cmd;
  if (standing_ != nullptr) {
    stride::core::policy::StandingInputs si;
    stride::core::policy::StandingOutputs so;
    for (int k = 0; k < 2; ++k) {
      si.c_m[k] = c[k];
      si.cdot_mps[k] = cd[k];
    }
    const Status s = standing_->step(si, so);
    if (s != Status::kOk && s != Status::kOutOfRange) return s;
    cmd.cddot_x_des_mps2 = so.cddot_des_mps2[0];
    cmd.cddot_y_des_mps2 = so.cddot_des_mps2[1];
  } else {
    cmd.cddot_x_des_mps2 = -kp_com_1ps2 * c[0] - kd_com_1ps * cd[0];
    cmd.cddot_y_des_mps2 = -kp_com_1ps2 * c[1] - kd_com_1ps * cd[1];
  }
  cmd.torso_yaw_des_rad = yaw_des_rad_;
  for (std::size_t a = 0; a < 4; ++a)
    cmd.ankle_q_rad[a] = em_.joint_pos_rad[8 + a], cmd.ankle_qd_radps[a] = em_.joint_vel_radps[8 + a];
  const Status s = ll_.step(e, est_.data(), cmd, ctx.dt_s, ll_out_);
  if (s == Status::kNonFinite) return s;
  // kInfeasible / kOutOfRange: the nearest feasible torques are used (and clamped again by the cycle).
  tau_out = ll_out_.tau_Nm;
  return Status::kOk;
}

}  // namespace stride::firmware
