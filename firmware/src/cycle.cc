#include "stride/firmware/cycle.h"

#include <cmath>

namespace stride::firmware {

using stride::core::Status;
namespace sv = stride::core::supervisor;

const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::kBoot:
      return "boot";
    case Mode::kPreflight:
      return "preflight";
    case Mode::kStand:
      return "stand";
    case Mode::kWalk:
      return "walk";
    case Mode::kSafeStop:
      return "safe-stop";
  }
  return "unknown";
}

Status FirmwareCycle::configure(const FirmwareConfig& cfg, const CycleResources& res) {
  if (res.io == nullptr || res.stand == nullptr) return Status::kInvalidArgument;
  if (sv::validate(cfg.limits) != Status::kOk) return Status::kInvalidArgument;
  cfg_ = &cfg;
  res_ = res;
  if (res_.log_every == 0) res_.log_every = 1;
  safe_.configure(cfg);
  sup_ = sv::Supervisor(cfg.limits);
  return Status::kOk;
}

Status FirmwareCycle::activate(std::int64_t now_ns) noexcept {
  if (cfg_ == nullptr) return Status::kNotReady;
  sup_.reset();
  m_ = Measurements{};
  cmd_ = ActuatorCommands{};
  tau_.fill(0.0);
  snap_ = StatusSnapshot{};
  cycle_ = 0;
  v_des_mps_ = cfg_->v_des_mps;
  estop_latched_ = false;
  stand_requested_ = false;
  saturations_ = 0;
  overruns_logged_ = 0;
  rx_frames_ = rx_rejected_ = rx_implausible_ = 0;
  preflight_ = {};
  mode_ = Mode::kBoot;
  ctrl_ = &zero_;
  t_mode_ns_ = now_ns;
  last_now_ns_ = now_ns;
  t_preflight_ok_ns_ = -1;
  preflight_timeout_logged_ = false;
  return Status::kOk;
}

void FirmwareCycle::warm(std::int64_t next_ns) noexcept {
  if ((mode_ == Mode::kStand || mode_ == Mode::kWalk) && ctrl_ != nullptr) ctrl_->warm(context(next_ns));
}

ControlContext FirmwareCycle::context(std::int64_t now_ns) const noexcept {
  ControlContext c;
  c.m = &m_;
  c.t_ns = now_ns;
  c.dt_s = static_cast<double>(cfg_->period_ns) * 1e-9;
  c.v_des_mps = v_des_mps_;
  return c;
}

void FirmwareCycle::event(LogKind k, std::uint8_t a, std::uint8_t b, float value,
                          std::int64_t now_ns) noexcept {
  if (res_.log == nullptr) return;
  LogRecord r;
  r.kind = k;
  r.a = a;
  r.b = b;
  r.mode = static_cast<std::uint8_t>(mode_);
  r.cycle = cycle_;
  r.t_ns = now_ns;
  r.value = value;
  (void)res_.log->log(r);
}

void FirmwareCycle::enter(Mode m, std::int64_t now_ns) noexcept {
  const ControlContext ctx = context(now_ns);
  switch (m) {
    case Mode::kBoot:
    case Mode::kPreflight:
      ctrl_ = &zero_;
      break;
    case Mode::kStand:
      ctrl_ = res_.stand;
      break;
    case Mode::kWalk:
      ctrl_ = res_.walk;
      break;
    case Mode::kSafeStop:
      ctrl_ = &safe_;
      break;
  }
  ctrl_->enter(ctx, cmd_.tau_Nm);  // the last command actually sent (clamped, finite)
  mode_ = m;
  t_mode_ns_ = now_ns;
  stop_requested_ = false;
  if (m == Mode::kPreflight) {
    t_preflight_ok_ns_ = -1;
    preflight_timeout_logged_ = false;
  }
  event(LogKind::kMode, static_cast<std::uint8_t>(m), 0, 0.0f, now_ns);
}

void FirmwareCycle::trip(const sv::Verdict& v, std::int64_t now_ns) noexcept {
  sup_.trip(v, cycle_, now_ns);
  event(LogKind::kTrip, static_cast<std::uint8_t>(v.reason), v.index, static_cast<float>(v.value), now_ns);
  if (mode_ != Mode::kSafeStop) enter(Mode::kSafeStop, now_ns);
}

void FirmwareCycle::error(sv::Reason why, std::int64_t now_ns) noexcept {
  trip(sv::Verdict{why, 0, 0.0}, now_ns);
}

void FirmwareCycle::handle(const Command& c, std::int64_t now_ns) noexcept {
  event(LogKind::kCommand, static_cast<std::uint8_t>(c.kind), 0, static_cast<float>(c.value), now_ns);
  switch (c.kind) {
    case CommandKind::kEStop:
      estop_latched_ = true;
      break;
    case CommandKind::kSetVdes: {
      double v = c.value;
      if (!std::isfinite(v)) break;
      if (v < cfg_->v_des_min_mps) v = cfg_->v_des_min_mps;
      if (v > cfg_->v_des_max_mps) v = cfg_->v_des_max_mps;
      v_des_mps_ = v;
      break;
    }
    case CommandKind::kStartWalking:
      // Resuming clears a controlled stop's latch; a fault still there latches it again.
      if (mode_ == Mode::kStand && res_.walk != nullptr) {
        sup_.clear_stop();
        enter(Mode::kWalk, now_ns);
      }
      break;
    case CommandKind::kStop:
      // The walk controller slows down and ends in double support first (cycle() switches once stopped()).
      if (mode_ == Mode::kWalk) {
        ctrl_->request_stop();
        stop_requested_ = true;
      }
      break;
    case CommandKind::kStand:
      stand_requested_ = true;
      break;
    case CommandKind::kReset:
      // Only once the safe-stop ramp is over and no e-stop is held.
      if (mode_ == Mode::kSafeStop && safe_.done()) {
        if (res_.estop != nullptr) res_.estop->store(false, std::memory_order_relaxed);
        estop_latched_ = false;
        sup_.reset();
        stand_requested_ = false;
        enter(Mode::kPreflight, now_ns);
      }
      break;
    case CommandKind::kNone:
      break;
  }
}

void FirmwareCycle::handle_commands(std::int64_t now_ns) noexcept {
  if (res_.estop != nullptr && res_.estop->load(std::memory_order_relaxed)) estop_latched_ = true;
  if (res_.commands == nullptr) return;
  Command c;
  for (int k = 0; k < 8 && res_.commands->pop(c); ++k) handle(c, now_ns);  // bounded per cycle
}

void FirmwareCycle::fill_supervisor_inputs(std::int64_t now_ns, const CycleTiming& timing) noexcept {
  sin_.now_ns = now_ns;
  sin_.nodes = m_.nodes;
  sin_.q_rad = m_.q_rad;
  sin_.qd_radps = m_.qd_radps;
  sin_.tau_meas_Nm = m_.tau_Nm;
  sin_.tau_cmd_Nm = tau_;
  sin_.imu_quat_wxyz = m_.imu_quat_wxyz;
  sin_.imu_gyro_radps = m_.imu_gyro_radps;
  sin_.imu_acc_mps2 = m_.imu_acc_mps2;
  sin_.foot_fz_N = {m_.foot_force_N[0][2], m_.foot_force_N[1][2]};
  sin_.consecutive_overruns = timing.consecutive_overruns;
  sin_.bus_off_mask = m_.bus_off_mask;
  sin_.estop = estop_latched_ || m_.hw_estop;
  sin_.check_commands = mode_ == Mode::kStand || mode_ == Mode::kWalk;
  sin_.check_tilt = true;
  sin_.controller_fault = false;
}

void FirmwareCycle::cycle(std::int64_t now_ns, const CycleTiming& timing) noexcept {
  if (cfg_ == nullptr) return;
  ++cycle_;
  timing_ = timing;
  last_now_ns_ = now_ns;

  // 1. read + decode
  m_.rx_frames = 0;
  m_.rx_rejected = 0;
  m_.rx_implausible = 0;
  res_.io->read(now_ns, m_);
  m_.t_ns = now_ns;
  rx_frames_ += m_.rx_frames;
  rx_rejected_ += m_.rx_rejected;
  rx_implausible_ += m_.rx_implausible;

  // 2. operator commands
  handle_commands(now_ns);

  if (mode_ == Mode::kBoot) enter(Mode::kPreflight, now_ns);

  // 3+4. supervise, control, supervise the command
  const ControlContext ctx = context(now_ns);
  if (mode_ == Mode::kPreflight) {
    fill_supervisor_inputs(now_ns, timing);
    preflight_ = sv::preflight(cfg_->limits, sin_, res_.tables_status);
    if (sin_.estop) preflight_ = sv::Verdict{sv::Reason::kEStop, 0, 1.0};
    if (preflight_.tripped()) {
      t_preflight_ok_ns_ = -1;
      const double t_s = static_cast<double>(now_ns - t_mode_ns_) * 1e-9;
      if (!preflight_timeout_logged_ && t_s > cfg_->preflight_timeout_s) {
        preflight_timeout_logged_ = true;
        event(LogKind::kPreflight, static_cast<std::uint8_t>(preflight_.reason), preflight_.index,
              static_cast<float>(preflight_.value), now_ns);
      }
    } else {
      if (t_preflight_ok_ns_ < 0) t_preflight_ok_ns_ = now_ns;
      const double ok_s = static_cast<double>(now_ns - t_preflight_ok_ns_) * 1e-9;
      if (ok_s >= cfg_->preflight_s && (cfg_->auto_stand || stand_requested_)) {
        event(LogKind::kPreflight, 0, 0, 0.0f, now_ns);
        enter(Mode::kStand, now_ns);
      }
    }
  }

  if (mode_ == Mode::kStand || mode_ == Mode::kWalk) {
    // Measurements first: a stale or insane robot must not even reach the controller.
    fill_supervisor_inputs(now_ns, timing);
    sin_.check_commands = false;
    sv::Verdict v = sup_.update(sin_, cycle_);
    if (!v.tripped()) {
      const Status st = ctrl_->step(ctx, tau_);
      fill_supervisor_inputs(now_ns, timing);
      sin_.controller_fault = st != Status::kOk;
      v = sup_.update(sin_, cycle_);
    }
    if (v.tripped()) {
      trip(v, now_ns);  // enters safe stop now: this cycle's torques are safe-stop torques
    } else if (mode_ == Mode::kWalk && sup_.stop_requested() && !stop_requested_) {
      // A fault that allows standing: the walk finishes its step and stops, then stand.
      const sv::Verdict& d = sup_.stop_cause().verdict;
      event(LogKind::kControlledStop, static_cast<std::uint8_t>(d.reason), d.index,
            static_cast<float>(d.value), now_ns);
      ctrl_->request_stop();
      stop_requested_ = true;
    } else if (mode_ == Mode::kWalk && stop_requested_ && ctrl_->stopped()) {
      stop_requested_ = false;
      enter(Mode::kStand,
            now_ns);  // stand takes over from the next cycle; this cycle's walk torques are sent
    }
  } else if (mode_ == Mode::kSafeStop) {
    // Keep recording a cause seen while already stopping (e.g. an e-stop during the ramp).
    if (!sup_.tripped()) {
      fill_supervisor_inputs(now_ns, timing);
      sin_.check_commands = false;
      const sv::Verdict v = sup_.update(sin_, cycle_);
      if (v.tripped())
        event(LogKind::kTrip, static_cast<std::uint8_t>(v.reason), v.index, static_cast<float>(v.value),
              now_ns);
    }
  }

  if (mode_ == Mode::kSafeStop) {
    (void)safe_.step(ctx, tau_);
  } else if (mode_ == Mode::kPreflight || mode_ == Mode::kBoot) {
    tau_.fill(0.0);
  }

  // 5. clamp, encode, write
  const bool enable =
      mode_ == Mode::kStand || mode_ == Mode::kWalk || (mode_ == Mode::kSafeStop && !safe_.done());
  for (int j = 0; j < kNumJoints; ++j) {
    double t = tau_[j];
    if (!std::isfinite(t) || !enable) t = 0.0;
    const double lim = cfg_->joints[j].tau_cmd_max_Nm;
    if (t > lim) {
      t = lim;
      ++saturations_;
    }
    if (t < -lim) {
      t = -lim;
      ++saturations_;
    }
    cmd_.tau_Nm[j] = t;
  }
  cmd_.torque_enable = enable;
  res_.io->write(now_ns, cmd_);

  // 6. status + log
  const sv::Trip& tr = sup_.last_trip();
  snap_.cycle = cycle_;
  snap_.t_ns = now_ns;
  snap_.mode = mode_;
  snap_.trip_reason = static_cast<std::uint8_t>(tr.verdict.reason);
  snap_.trip_index = tr.verdict.index;
  snap_.trip_value = tr.verdict.value;
  snap_.trip_cycle = tr.cycle;
  snap_.v_des_mps = v_des_mps_;
  snap_.safe_stop_scale = mode_ == Mode::kSafeStop ? safe_.scale() : 1.0;
  snap_.overruns = timing.overruns;
  snap_.log_dropped = res_.log != nullptr ? res_.log->dropped() : 0;
  snap_.rx_frames = rx_frames_;
  snap_.rx_rejected = rx_rejected_;
  snap_.rx_implausible = rx_implausible_;
  snap_.torque_enabled = enable;
  snap_.degraded_rt = timing.degraded_rt;
  snap_.preflight_reason = static_cast<std::uint8_t>(preflight_.reason);
  snap_.preflight_index = preflight_.index;
  if (res_.status != nullptr) res_.status->write(snap_);

  if (res_.log != nullptr) {
    if (timing.overruns > overruns_logged_) {
      overruns_logged_ = timing.overruns;
      event(LogKind::kOverrun, 0, 0, static_cast<float>(timing.consecutive_overruns), now_ns);
    }
    if (cycle_ % res_.log_every == 0) {
      LogRecord r;
      r.kind = LogKind::kCycle;
      r.mode = static_cast<std::uint8_t>(mode_);
      r.cycle = cycle_;
      r.t_ns = now_ns;
      r.wake_latency_ns = timing.wake_latency_ns;
      r.compute_ns = timing.last_compute_ns;
      r.v_des_mps = static_cast<float>(v_des_mps_);
      r.scale = static_cast<float>(snap_.safe_stop_scale);
      for (int j = 0; j < kNumJoints; ++j) {
        r.q_rad[j] = static_cast<float>(m_.q_rad[j]);
        r.qd_radps[j] = static_cast<float>(m_.qd_radps[j]);
        r.tau_cmd_Nm[j] = static_cast<float>(cmd_.tau_Nm[j]);
      }
      (void)res_.log->log(r);
    }
  }
}

void FirmwareCycle::deactivate(std::int64_t now_ns) noexcept {
  if (cfg_ == nullptr) return;
  cmd_ = ActuatorCommands{};
  res_.io->write(now_ns, cmd_);
}

}  // namespace stride::firmware
