#pragma once
/// @file
/// The firmware's decoded measurements (robot_io.h) as the core estimator's
/// input (core/estimation). Shared by the stand and walk controllers. RT-safe.

#include "stride/core/estimation/state_estimator.h"
#include "stride/firmware/controllers.h"

namespace stride::firmware {

/// Fills `out` from this cycle's context (time in s from ctx.t_ns). RT-safe.
inline void to_core_measurements(const ControlContext& ctx,
                                 stride::core::estimation::Measurements& out) noexcept {
  const Measurements& m = *ctx.m;
  out.t_s = static_cast<double>(ctx.t_ns) * 1e-9;
  out.joint_pos_rad = m.q_rad;
  out.joint_vel_radps = m.qd_radps;
  out.joint_torque_Nm = m.tau_Nm;
  out.quat_WT = m.imu_quat_wxyz;
  out.omega_T_radps = m.imu_gyro_radps;
  out.acc_T_mps2 = m.imu_acc_mps2;      // specific force, torso frame
  out.foot_force_W_N = m.foot_force_N;  // Ground axes at the point foot (drivers/PROTOCOL.md)
}

}  // namespace stride::firmware
