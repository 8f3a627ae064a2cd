#include "stride/core/supervisor/supervisor.h"

#include <cmath>

namespace stride::core::supervisor {

const char* to_string(Reason r) noexcept {
  switch (r) {
    case Reason::kNone:
      return "none";
    case Reason::kEStop:
      return "e-stop";
    case Reason::kBusOff:
      return "bus-off";
    case Reason::kNodeStale:
      return "node data stale or missing";
    case Reason::kNodeFault:
      return "node emergency (EMCY)";
    case Reason::kNonFinite:
      return "non-finite value";
    case Reason::kOutOfRange:
      return "value out of range";
    case Reason::kJointLimit:
      return "joint limit";
    case Reason::kTorqueLimit:
      return "torque limit";
    case Reason::kOverruns:
      return "repeated overruns";
    case Reason::kTilt:
      return "torso tilt (fall)";
    case Reason::kControllerFault:
      return "controller fault";
    case Reason::kPreflight:
      return "preflight failed";
    case Reason::kNodeLossy:
      return "node data held too often";
  }
  return "unknown";
}

namespace {

constexpr Verdict make(Reason r, int index, double value) noexcept {
  return Verdict{r, static_cast<std::uint8_t>(index), value};
}

Verdict check_nodes(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  for (int n = 0; n < lim.num_nodes; ++n) {
    if (in.nodes[n].emcy) return make(Reason::kNodeFault, n, 0.0);
  }
  for (int n = 0; n < lim.num_nodes; ++n) {
    const NodeHealth& h = in.nodes[n];
    if (!h.seen) return make(Reason::kNodeStale, n, INFINITY);
    const std::int64_t age_ns = in.now_ns - h.last_rx_ns;
    if (age_ns > stale_bound_ns(lim, n))
      return make(Reason::kNodeStale, n, static_cast<double>(age_ns) * 1e-9);
  }
  return {};
}

Verdict check_finite(const SupervisorInputs& in) noexcept {
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(in.q_rad[j])) return make(Reason::kNonFinite, kChJointQ + j, in.q_rad[j]);
    if (!std::isfinite(in.qd_radps[j])) return make(Reason::kNonFinite, kChJointQd + j, in.qd_radps[j]);
    if (!std::isfinite(in.tau_meas_Nm[j]))
      return make(Reason::kNonFinite, kChJointTau + j, in.tau_meas_Nm[j]);
  }
  for (double v : in.imu_quat_wxyz)
    if (!std::isfinite(v)) return make(Reason::kNonFinite, kChImuQuat, v);
  for (double v : in.imu_gyro_radps)
    if (!std::isfinite(v)) return make(Reason::kNonFinite, kChImuGyro, v);
  for (double v : in.imu_acc_mps2)
    if (!std::isfinite(v)) return make(Reason::kNonFinite, kChImuAcc, v);
  for (int f = 0; f < kNumFeet; ++f)
    if (!std::isfinite(in.foot_fz_N[f])) return make(Reason::kNonFinite, kChFootForce + f, in.foot_fz_N[f]);
  return {};
}

Verdict check_commands_finite(const SupervisorInputs& in) noexcept {
  for (int j = 0; j < kNumJoints; ++j)
    if (!std::isfinite(in.tau_cmd_Nm[j])) return make(Reason::kNonFinite, kChTauCmd + j, in.tau_cmd_Nm[j]);
  return {};
}

Verdict check_ranges(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  for (int j = 0; j < kNumJoints; ++j) {
    if (std::fabs(in.qd_radps[j]) > lim.joints[j].qd_max_radps)
      return make(Reason::kOutOfRange, kChJointQd + j, in.qd_radps[j]);
  }
  const auto& q = in.imu_quat_wxyz;
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::fabs(norm - 1.0) > lim.quat_norm_tol) return make(Reason::kOutOfRange, kChImuQuat, norm);
  for (double v : in.imu_gyro_radps)
    if (std::fabs(v) > lim.gyro_max_radps) return make(Reason::kOutOfRange, kChImuGyro, v);
  for (double v : in.imu_acc_mps2)
    if (std::fabs(v) > lim.acc_max_mps2) return make(Reason::kOutOfRange, kChImuAcc, v);
  for (int f = 0; f < kNumFeet; ++f) {
    const double fz = in.foot_fz_N[f];
    if (fz < lim.foot_force_min_N || fz > lim.foot_force_max_N)
      return make(Reason::kOutOfRange, kChFootForce + f, fz);
  }
  return {};
}

Verdict check_joint_limits(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  for (int j = 0; j < kNumJoints; ++j) {
    const double q = in.q_rad[j];
    if (q < lim.joints[j].q_min_rad || q > lim.joints[j].q_max_rad) return make(Reason::kJointLimit, j, q);
  }
  return {};
}

Verdict check_torques(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  for (int j = 0; j < kNumJoints; ++j) {
    if (std::fabs(in.tau_meas_Nm[j]) > lim.tau_meas_trip_factor * lim.joints[j].tau_max_Nm)
      return make(Reason::kTorqueLimit, j, in.tau_meas_Nm[j]);
  }
  if (in.check_commands) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::fabs(in.tau_cmd_Nm[j]) > lim.tau_cmd_trip_factor * lim.joints[j].tau_max_Nm)
        return make(Reason::kTorqueLimit, j, in.tau_cmd_Nm[j]);
    }
  }
  return {};
}

double tilt_rad(const std::array<double, 4>& q) noexcept {
  // z component of the torso's z axis in the world: 1 - 2 (x^2 + y^2), on the normalised quaternion.
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (!(n2 > 0.0)) return M_PI;
  double c = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) / n2;
  c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
  return std::acos(c);
}

}  // namespace

Verdict check(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  if (in.estop) return make(Reason::kEStop, 0, 1.0);
  for (int b = 0; b < lim.num_buses; ++b)
    if (in.bus_off_mask & (1u << b)) return make(Reason::kBusOff, b, 1.0);
  if (Verdict v = check_nodes(lim, in); v.tripped()) return v;
  if (Verdict v = check_finite(in); v.tripped()) return v;
  if (in.check_commands) {
    if (Verdict v = check_commands_finite(in); v.tripped()) return v;
  }
  if (Verdict v = check_ranges(lim, in); v.tripped()) return v;
  if (Verdict v = check_joint_limits(lim, in); v.tripped()) return v;
  if (Verdict v = check_torques(lim, in); v.tripped()) return v;
  if (in.check_tilt) {
    const double tilt = tilt_rad(in.imu_quat_wxyz);
    if (tilt > lim.tilt_max_rad) return make(Reason::kTilt, 0, tilt);
  }
  if (in.consecutive_overruns >= lim.max_consecutive_overruns)
    return make(Reason::kOverruns, 0, static_cast<double>(in.consecutive_overruns));
  if (in.controller_fault) return make(Reason::kControllerFault, 0, 0.0);
  return {};
}

std::int64_t stale_bound_ns(const SupervisorLimits& lim, int n) noexcept {
  if (n < 0 || n >= kMaxNodes) return 0;
  const std::int64_t d = lim.node_deadline_ns[n], s = lim.node_stop_deadline_ns[n];
  return s > d ? s : d;
}

Verdict degraded(const SupervisorLimits& lim, const SupervisorInputs& in) noexcept {
  for (int n = 0; n < lim.num_nodes; ++n) {
    const NodeHealth& h = in.nodes[n];
    if (!h.seen) continue;  // never seen is a trip (check_nodes)
    const std::int64_t age_ns = in.now_ns - h.last_rx_ns;
    if (age_ns > lim.node_deadline_ns[n] && age_ns <= stale_bound_ns(lim, n))
      return make(Reason::kNodeStale, n, static_cast<double>(age_ns) * 1e-9);
  }
  return {};
}

Verdict preflight(const SupervisorLimits& lim, const SupervisorInputs& in, Status tables_status) noexcept {
  if (!ok(tables_status)) return make(Reason::kPreflight, static_cast<int>(tables_status), 0.0);
  for (int n = 0; n < lim.num_nodes; ++n) {
    const NodeHealth& h = in.nodes[n];
    if (!h.heartbeat_seen) return make(Reason::kNodeStale, n, INFINITY);
    const std::int64_t age_ns = in.now_ns - h.last_heartbeat_ns;
    if (age_ns > lim.heartbeat_timeout_ns)
      return make(Reason::kNodeStale, n, static_cast<double>(age_ns) * 1e-9);
  }
  SupervisorInputs pre = in;
  pre.check_commands = false;
  pre.controller_fault = false;
  return check(lim, pre);
}

Status validate(const SupervisorLimits& lim) noexcept {
  if (lim.num_nodes < 0 || lim.num_nodes > kMaxNodes) return Status::kInvalidArgument;
  if (lim.num_buses < 0 || lim.num_buses > kMaxBuses) return Status::kInvalidArgument;
  for (int n = 0; n < lim.num_nodes; ++n)
    if (lim.node_deadline_ns[n] <= 0) return Status::kInvalidArgument;
  for (const JointLimits& j : lim.joints) {
    if (!(j.q_min_rad < j.q_max_rad) || !(j.qd_max_radps > 0.0) || !(j.tau_max_Nm > 0.0))
      return Status::kInvalidArgument;
  }
  if (!(lim.tau_cmd_trip_factor >= 1.0) || !(lim.tau_meas_trip_factor >= 1.0) ||
      !(lim.gyro_max_radps > 0.0) || !(lim.acc_max_mps2 > 0.0) || !(lim.quat_norm_tol > 0.0) ||
      !(lim.foot_force_min_N < lim.foot_force_max_N) || !(lim.tilt_max_rad > 0.0) ||
      lim.max_consecutive_overruns == 0 || lim.heartbeat_timeout_ns <= 0 ||
      !(lim.foot_force_step_max_N > 0.0) || !(lim.joint_jump_margin_rad >= 0.0) ||
      !(lim.held_fraction_stop >= 0.0) || !(lim.held_fraction_stop <= 1.0) ||
      !(lim.held_fraction_tau_s > 0.0))
    return Status::kInvalidArgument;
  return Status::kOk;
}

bool joint_sample_plausible(const SupervisorLimits& lim, int joint, const JointSample& prev,
                            const JointSample& s, double dt_s) noexcept {
  if (joint < 0 || joint >= kNumJoints) return false;
  const JointLimits& jl = lim.joints[joint];
  if (!std::isfinite(s.q_rad) || !std::isfinite(s.qd_radps) || !std::isfinite(s.tau_Nm)) return false;
  return std::fabs(s.q_rad - prev.q_rad) <= jl.qd_max_radps * dt_s + lim.joint_jump_margin_rad;
}

bool joint_sample_confirms(const SupervisorLimits& lim, int joint, const JointSample& pending,
                           const JointSample& s, double dt_s) noexcept {
  if (joint < 0 || joint >= kNumJoints) return false;
  if (!std::isfinite(s.q_rad) || !std::isfinite(s.qd_radps) || !std::isfinite(s.tau_Nm)) return false;
  return std::fabs(s.q_rad - pending.q_rad) <=
         lim.joints[joint].qd_max_radps * dt_s + lim.joint_jump_margin_rad;
}

bool quat_plausible(const SupervisorLimits& lim, const std::array<double, 4>& q) noexcept {
  for (double v : q)
    if (!std::isfinite(v)) return false;
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::fabs(norm - 1.0) <= lim.quat_norm_tol;
}

bool foot_sample_plausible(const SupervisorLimits& lim, double fz_prev_N, double fz_N) noexcept {
  if (!std::isfinite(fz_N) || fz_N < lim.foot_force_min_N || fz_N > lim.foot_force_max_N) return false;
  return std::fabs(fz_N - fz_prev_N) <= lim.foot_force_step_max_N;
}

bool foot_sample_confirms(const SupervisorLimits& lim, double fz_pending_N, double fz_N) noexcept {
  return std::isfinite(fz_N) && std::fabs(fz_N - fz_pending_N) <= lim.foot_force_step_max_N;
}

bool imu_sample_plausible(const SupervisorLimits& lim, const std::array<double, 3>& gyro_radps,
                          const std::array<double, 3>& acc_mps2) noexcept {
  for (double v : gyro_radps)
    if (!std::isfinite(v) || std::fabs(v) > lim.gyro_max_radps) return false;
  for (double v : acc_mps2)
    if (!std::isfinite(v) || std::fabs(v) > lim.acc_max_mps2) return false;
  return true;
}

void Supervisor::reset() noexcept {
  latched_ = false;
  trip_ = Trip{};
  clear_stop();
  held_fraction_.fill(0.0);
  held_prev_.fill(0);
  held_t_ns_ = 0;
  held_started_ = false;
}

void Supervisor::track_held(const SupervisorInputs& in) noexcept {
  if (!held_started_) {
    held_started_ = true;
    held_t_ns_ = in.now_ns;
    for (int n = 0; n < kMaxNodes; ++n) held_prev_[n] = in.nodes[n].held_cycles;
    return;
  }
  const double dt_s = static_cast<double>(in.now_ns - held_t_ns_) * 1e-9;
  if (!(dt_s > 0.0)) return;  // a second call in the same cycle
  held_t_ns_ = in.now_ns;
  double a = limits_.held_fraction_tau_s > 0.0 ? dt_s / limits_.held_fraction_tau_s : 1.0;
  if (a > 1.0) a = 1.0;
  for (int n = 0; n < limits_.num_nodes; ++n) {
    const std::uint32_t h = in.nodes[n].held_cycles;
    const double held = h != held_prev_[n] ? 1.0 : 0.0;
    held_prev_[n] = h;
    held_fraction_[n] += a * (held - held_fraction_[n]);
  }
}

Verdict Supervisor::update(const SupervisorInputs& in, std::uint64_t cycle) noexcept {
  if (latched_) return trip_.verdict;
  const Verdict v = check(limits_, in);
  if (v.tripped()) {
    trip(v, cycle, in.now_ns);
    return v;
  }
  track_held(in);
  if (!stop_latched_) {
    Verdict d = degraded(limits_, in);
    if (!d.tripped() && limits_.held_fraction_stop > 0.0) {
      for (int n = 0; n < limits_.num_nodes; ++n) {
        if (held_fraction_[n] > limits_.held_fraction_stop) {
          d = make(Reason::kNodeLossy, n, held_fraction_[n]);
          break;
        }
      }
    }
    if (d.tripped()) {
      stop_latched_ = true;
      stop_ = Trip{d, cycle, in.now_ns};
    }
  }
  return v;
}

void Supervisor::trip(const Verdict& v, std::uint64_t cycle, std::int64_t t_ns) noexcept {
  if (latched_ || !v.tripped()) return;
  latched_ = true;
  trip_ = Trip{v, cycle, t_ns};
}

}  // namespace stride::core::supervisor
