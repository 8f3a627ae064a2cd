#include "stride/firmware/can_robot_io.h"

#include <cmath>
#include <ctime>

namespace stride::firmware {

using stride::core::Status;
namespace drv = stride::drivers;
namespace proto = stride::drivers::proto;
namespace sv = stride::core::supervisor;

namespace {
// Elapsed-time bookkeeping of wait_step() (a wait that returns early must not be counted
// as the whole slice, or the timeouts would shrink with every frame that arrives).
std::int64_t monotonic_ns_for_wait() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

FirmwareConfig master_config_for(const drv::BusMap& map, double tau_cmd_max_Nm, double safe_kd_Nms_per_rad,
                                 int drive_cmd_timeout_syncs) {
  FirmwareConfig cfg;
  for (int b = 0; b < map.num_buses; ++b) {
    BusConfig bc;
    bc.name = map.buses[static_cast<std::size_t>(b)].name.data();
    bc.kind = BusKind::kInProcess;
    cfg.buses.push_back(bc);
  }
  for (std::uint8_t node : proto::kAllNodes) {
    NodeConfig nc;
    nc.id = node;
    nc.bus = static_cast<std::uint8_t>(map.bus_of(node));
    const int j = proto::joint_of_node(node);
    nc.kind = j >= 0 ? NodeKind::kJoint : node == proto::kImuNode ? NodeKind::kImu : NodeKind::kFoot;
    nc.index = static_cast<std::uint8_t>(j >= 0 ? j : node == proto::kFootRightNode ? 1 : 0);
    cfg.nodes.push_back(nc);
  }
  for (JointConfig& jc : cfg.joints) {
    jc.tau_cmd_max_Nm = tau_cmd_max_Nm;
    jc.safe_kd_Nms_per_rad = safe_kd_Nms_per_rad;
  }
  cfg.drive_cmd_timeout_syncs = drive_cmd_timeout_syncs;
  cfg.limits.num_nodes = static_cast<int>(cfg.nodes.size());
  cfg.limits.num_buses = map.num_buses;
  return cfg;
}

Status CanRobotIo::configure(const FirmwareConfig& cfg, std::span<drv::CanBus* const> buses) {
  if (buses.size() != cfg.buses.size() || buses.size() > static_cast<std::size_t>(kMaxBuses))
    return Status::kInvalidArgument;
  cfg_ = &cfg;
  num_buses_ = static_cast<int>(buses.size());
  for (int b = 0; b < num_buses_; ++b) {
    if (buses[b] == nullptr) return Status::kInvalidArgument;
    buses_[b] = buses[b];
  }
  node_slot_.fill(-1);
  for (std::size_t k = 0; k < cfg.nodes.size(); ++k)
    node_slot_[cfg.nodes[k].id] = static_cast<std::int8_t>(k);
  // The drives answer on the protocol's fixed ids; a config whose node ids disagree with the
  // protocol's node numbering would silently misroute, so refuse it.
  for (const NodeConfig& n : cfg.nodes) {
    if (n.kind == NodeKind::kJoint && n.id != proto::joint_node(n.index)) return Status::kInvalidArgument;
    if (n.kind == NodeKind::kImu && n.id != proto::kImuNode) return Status::kInvalidArgument;
    if (n.kind == NodeKind::kFoot && n.id != proto::foot_node(n.index)) return Status::kInvalidArgument;
  }
  for (int b = 0; b < num_buses_; ++b) {
    drv::RestartPolicy rp;
    rp.mode = drv::RestartPolicy::Mode::kAuto;
    buses_[b]->set_restart_policy(rp);
  }
  m_ = Measurements{};
  drive_state_.fill(proto::DriveState::kDisabled);
  cycles_since_accept_.fill(0);
  accepted_once_.fill(false);
  pending_valid_.fill(false);
  sensor_fault_.fill(false);
  return Status::kOk;
}

Status CanRobotIo::activate() {
  if (cfg_ == nullptr) return Status::kNotReady;
  std::array<drv::CanFrame, kNumJoints + 1> frames{};
  for (int b = 0; b < num_buses_; ++b) {
    std::size_t n = 0;
    for (const NodeConfig& node : cfg_->nodes) {
      if (node.bus != b || node.kind != NodeKind::kJoint) continue;
      proto::JointConfig jc;
      jc.tau_max_Nm = cfg_->joints[node.index].tau_cmd_max_Nm;
      jc.kd_safe_Nmspr = cfg_->joints[node.index].safe_kd_Nms_per_rad;
      jc.cmd_timeout_syncs = static_cast<std::uint8_t>(cfg_->drive_cmd_timeout_syncs);
      jc.config_id = 1;
      if (proto::encode(node.id, jc, false, frames[n]) == proto::EncodeError::kOk) ++n;
    }
    proto::Nmt start;
    start.command = proto::NmtCommand::kStart;
    start.node = 0;
    if (proto::encode(start, frames[n]) == proto::EncodeError::kOk) ++n;
    const drv::IoResult r = buses_[b]->write(std::span<const drv::CanFrame>(frames.data(), n));
    if (r.status != Status::kOk) return r.status;
  }
  return Status::kOk;
}

void CanRobotIo::deactivate() {
  drv::CanFrame f;
  proto::Nmt stop;
  stop.command = proto::NmtCommand::kStop;
  if (proto::encode(stop, f) != proto::EncodeError::kOk) return;
  for (int b = 0; b < num_buses_; ++b) (void)buses_[b]->write(std::span<const drv::CanFrame>(&f, 1));
}

void CanRobotIo::apply(const drv::CanFrame& f) noexcept {
  proto::Message msg;
  if (proto::decode(f, msg, &codec_) != proto::DecodeError::kOk) {
    ++rx_rejected_;
    return;
  }
  const std::uint8_t node = msg.id.node;
  const int slot = node < node_slot_.size() ? node_slot_[node] : -1;
  switch (msg.id.kind) {
    case proto::MsgKind::kJointState: {
      if (slot < 0) break;
      const NodeConfig& nc = cfg_->nodes[static_cast<std::size_t>(slot)];
      const JointConfig& jc = cfg_->joints[nc.index];
      const proto::JointState& s = msg.joint_state;
      sv::JointSample js{jc.sign * (s.q_rad - jc.offset_rad), jc.sign * s.qd_radps, jc.sign * s.tau_Nm};
      drive_state_[nc.index] = s.state;
      if (s.state == proto::DriveState::kEstop) hw_estop_ = true;
      // Lockstep completeness counts the frame whatever its content.
      if (s.sync_counter != node_sync_[slot]) step_mask_[slot] = 0;
      node_sync_[slot] = s.sync_counter;
      step_mask_[slot] |= 0x1;
      if (accepted_once_[slot]) {
        const sv::JointSample prev{m_.q_rad[nc.index], m_.qd_radps[nc.index], m_.tau_Nm[nc.index]};
        const bool ok =
            sv::joint_sample_plausible(cfg_->limits, nc.index, prev, js,
                                       period_s(cycles_since_accept_[slot] + 1)) ||
            (pending_valid_[slot] &&
             sv::joint_sample_confirms(cfg_->limits, nc.index, pending_joint_[slot], js, period_s(1)));
        if (!ok) {
          reject(slot);
          pending_joint_[slot] = js;
          break;
        }
      }
      m_.q_rad[nc.index] = js.q_rad;
      m_.qd_radps[nc.index] = js.qd_radps;
      m_.tau_Nm[nc.index] = js.tau_Nm;
      accept(slot);
      break;
    }
    case proto::MsgKind::kImuGyro:
      if (slot < 0) break;
      if (msg.imu_gyro.sync_counter != node_sync_[slot]) step_mask_[slot] = 0;
      node_sync_[slot] = msg.imu_gyro.sync_counter;
      step_mask_[slot] |= 0x1;
      // The gyro frame carries the IMU's freshness; a rejected or sensor-faulted one is held.
      // A second out-of-range rate in a row is real and is passed to the checks.
      if (sensor_fault_[slot] ||
          (!sv::imu_sample_plausible(cfg_->limits, msg.imu_gyro.w_I_radps, m_.imu_acc_mps2) &&
           !(pending_valid_[slot] && std::isfinite(msg.imu_gyro.w_I_radps[0]) &&
             std::isfinite(msg.imu_gyro.w_I_radps[1]) && std::isfinite(msg.imu_gyro.w_I_radps[2])))) {
        reject(slot);
        break;
      }
      m_.imu_gyro_radps = msg.imu_gyro.w_I_radps;
      accept(slot);
      break;
    case proto::MsgKind::kImuAccel:
      if (slot < 0) break;
      step_mask_[slot] |= 0x2;
      if (sensor_fault_[slot] ||
          !sv::imu_sample_plausible(cfg_->limits, m_.imu_gyro_radps, msg.imu_accel.f_I_mps2)) {
        ++m_.nodes[slot].rejected;
        ++rx_implausible_;
        break;
      }
      m_.imu_acc_mps2 = msg.imu_accel.f_I_mps2;
      break;
    case proto::MsgKind::kImuQuat:
      if (slot < 0) break;
      step_mask_[slot] |= 0x4;
      if (sensor_fault_[slot] || !sv::quat_plausible(cfg_->limits, msg.imu_quat.q_WI)) {
        ++m_.nodes[slot].rejected;
        ++rx_implausible_;
        break;
      }
      m_.imu_quat_wxyz = msg.imu_quat.q_WI;
      break;
    case proto::MsgKind::kFootForce: {
      if (slot < 0) break;
      const NodeConfig& nc = cfg_->nodes[static_cast<std::size_t>(slot)];
      if (msg.foot_force.sync_counter != node_sync_[slot]) step_mask_[slot] = 0;
      node_sync_[slot] = msg.foot_force.sync_counter;
      step_mask_[slot] |= 0x1;
      const double fz = msg.foot_force.f_N[2];
      bool ok = std::isfinite(msg.foot_force.f_N[0]) && std::isfinite(msg.foot_force.f_N[1]) &&
                !sensor_fault_[slot];
      if (ok && accepted_once_[slot]) {
        ok = sv::foot_sample_plausible(cfg_->limits, m_.foot_force_N[nc.index][2], fz) ||
             (pending_valid_[slot] && sv::foot_sample_confirms(cfg_->limits, pending_fz_N_[slot], fz));
      }
      if (!ok) {
        reject(slot);
        pending_fz_N_[slot] = fz;
        break;
      }
      m_.foot_force_N[nc.index] = msg.foot_force.f_N;
      accept(slot);
      break;
    }
    case proto::MsgKind::kHeartbeat:
      if (slot < 0) break;
      got_heartbeat_[slot] = true;
      break;
    case proto::MsgKind::kEmcy:
      if (slot < 0) break;
      // A sensor node's sensor fault is a data dropout: its samples are held (and count against
      // its hold bound) until it reports the fault cleared. Every other emergency trips.
      if (cfg_->nodes[static_cast<std::size_t>(slot)].kind != NodeKind::kJoint &&
          msg.emcy.code == proto::EmcyCode::kSensorFault) {
        sensor_fault_[slot] = true;
      } else if (msg.emcy.code == proto::EmcyCode::kNoError) {
        sensor_fault_[slot] = false;
      } else {
        m_.nodes[slot].emcy = true;
      }
      break;
    case proto::MsgKind::kEstop:
      if (msg.estop.source != 0) hw_estop_ = true;  // an e-stop from a node (or a hardware button node)
      break;
    default:
      break;  // SYNC, commands and configs of other masters, moments: not used here
  }
}

double CanRobotIo::period_s(std::uint32_t cycles) const noexcept {
  return static_cast<double>(cycles) * static_cast<double>(cfg_->period_ns) * 1e-9;
}

void CanRobotIo::accept(int slot) noexcept {
  got_data_[slot] = true;
  accepted_once_[slot] = true;
  pending_valid_[slot] = false;
}

void CanRobotIo::reject(int slot) noexcept {
  ++m_.nodes[slot].rejected;
  ++rx_implausible_;
  pending_valid_[slot] = true;
}

void CanRobotIo::drain() noexcept {
  std::array<drv::CanFrame, kBatch> buf;
  for (int b = 0; b < num_buses_; ++b) {
    for (int k = 0; k < kMaxBatches; ++k) {
      const drv::IoResult r = buses_[b]->read(std::span<drv::CanFrame>(buf.data(), buf.size()));
      for (std::uint32_t i = 0; i < r.count; ++i) apply(buf[i]);
      rx_frames_ += r.count;
      if (r.count < buf.size()) break;
    }
  }
}

void CanRobotIo::read(std::int64_t now_ns, Measurements& m) noexcept {
  if (cfg_ == nullptr) return;
  drain();
  m_.bus_off_mask = 0;
  for (int b = 0; b < num_buses_; ++b) {
    if (buses_[b]->status().state == drv::BusState::kBusOff) m_.bus_off_mask |= 1u << b;
  }
  for (std::size_t k = 0; k < cfg_->nodes.size(); ++k) {
    if (got_data_[k]) {
      m_.nodes[k].last_rx_ns = now_ns;
      m_.nodes[k].seen = true;
      got_data_[k] = false;
      cycles_since_accept_[k] = 0;
    } else if (m_.nodes[k].seen) {
      // Nothing new (lost, late or rejected): the last good value stands, its age is
      // now_ns - last_rx_ns, and the supervisor's node deadline bounds the hold.
      ++m_.nodes[k].held_cycles;
      ++cycles_since_accept_[k];
    }
    if (got_heartbeat_[k]) {
      m_.nodes[k].last_heartbeat_ns = now_ns;
      m_.nodes[k].heartbeat_seen = true;
      got_heartbeat_[k] = false;
    }
  }
  m_.hw_estop = hw_estop_;
  m_.rx_frames = rx_frames_;
  m_.rx_rejected = rx_rejected_;
  m_.rx_implausible = rx_implausible_;
  rx_frames_ = rx_rejected_ = rx_implausible_ = 0;
  m_.t_ns = now_ns;
  m = m_;
}

void CanRobotIo::write(std::int64_t, const ActuatorCommands& c) noexcept {
  if (cfg_ == nullptr) return;
  const std::uint8_t next = proto::next_sync_counter(sync_);
  std::array<drv::CanFrame, kMaxNodes + 2> frames;
  for (int b = 0; b < num_buses_; ++b) {
    std::size_t n = 0;
    if (c.estop) {
      proto::Estop e;
      e.reason = proto::kEstopSupervisor;
      e.source = 0;
      if (proto::encode(e, frames[n]) == proto::EncodeError::kOk) ++n;
    }
    for (const NodeConfig& node : cfg_->nodes) {
      if (node.bus != b || node.kind != NodeKind::kJoint) continue;
      const int j = node.index;
      proto::JointCommand jc;
      jc.sync_counter = next;  // the SYNC at which it takes effect (PROTOCOL.md section 4)
      jc.q_des_rad = 0.0;
      jc.qd_des_radps = 0.0;
      if (c.torque_enable) {
        const proto::DriveState s = drive_state_[j];
        if (s == proto::DriveState::kEnabled || s == proto::DriveState::kTorque) {
          jc.control = proto::JointControl::kTorque;
          jc.tau_Nm = cfg_->joints[j].sign * c.tau_Nm[j];
        } else {
          jc.control = proto::JointControl::kEnableRequest;  // handshake: tau must be 0
        }
      } else if (c.damping) {
        jc.control = proto::JointControl::kDamping;
      } else {
        jc.control = proto::JointControl::kDisable;
      }
      if (!std::isfinite(jc.tau_Nm)) jc.tau_Nm = 0.0;
      if (proto::encode(node.id, jc, frames[n]) == proto::EncodeError::kOk) ++n;
    }
    proto::Sync s;
    s.counter = next;
    if (proto::encode(s, frames[n]) == proto::EncodeError::kOk) ++n;
    const drv::IoResult r = buses_[b]->write(std::span<const drv::CanFrame>(frames.data(), n));
    if (r.count < n) tx_dropped_ += n - r.count;
  }
  sync_ = next;
}

bool CanRobotIo::step_complete() const noexcept {
  // Joint: its state; IMU: gyro (carries the counter), accel, quaternion; foot: its force.
  for (std::size_t k = 0; k < cfg_->nodes.size(); ++k) {
    const std::uint8_t want = cfg_->nodes[k].kind == NodeKind::kImu ? 0x7 : 0x1;
    if (node_sync_[k] != sync_ || (step_mask_[k] & want) != want) return false;
  }
  return true;
}

bool CanRobotIo::wait_step(std::int64_t timeout_ns) noexcept {
  if (cfg_ == nullptr || sync_ == 0) return true;  // nothing asked yet
  // Waits until every node has answered the last SYNC. It blocks on one bus that still has
  // a node missing (its answer wakes the wait; no polling in short slices, which costs a
  // timer tick per slice where timers are coarse, e.g. inside user-mode Linux). Once some
  // node has answered, the simulator is alive: a node still missing after kGrace_ns more
  // is left to the supervisor's per-node deadline (stale data), instead of stalling the
  // loop (which would read as overruns).
  constexpr std::int64_t kSlice_ns = 10'000'000;
  constexpr std::int64_t kGrace_ns = 20'000'000;
  std::int64_t left = timeout_ns;
  std::int64_t grace_left = -1;
  for (;;) {
    drain();
    // The last bus with a node missing: a simulator answers bus after bus, so one wake-up
    // per cycle is the usual case.
    int missing_bus = -1;
    for (std::size_t k = 0; k < cfg_->nodes.size(); ++k) {
      const std::uint8_t want = cfg_->nodes[k].kind == NodeKind::kImu ? 0x7 : 0x1;
      if (node_sync_[k] == sync_ && (step_mask_[k] & want) == want) continue;
      if (cfg_->nodes[k].bus > missing_bus) missing_bus = cfg_->nodes[k].bus;
    }
    if (missing_bus < 0) return true;  // step complete
    if (grace_left < 0) {
      for (std::size_t k = 0; k < cfg_->nodes.size(); ++k)
        if (node_sync_[k] == sync_ && step_mask_[k] != 0) grace_left = kGrace_ns;
    }
    if (grace_left == 0) return true;
    if (left <= 0) return grace_left >= 0;
    std::int64_t w = left < kSlice_ns ? left : kSlice_ns;
    if (grace_left > 0 && grace_left < w) w = grace_left;
    const std::int64_t t0 = monotonic_ns_for_wait();
    (void)buses_[missing_bus]->wait_readable(w);
    const std::int64_t used = monotonic_ns_for_wait() - t0;
    const std::int64_t spent = used < w ? (used > 0 ? used : 0) : w;
    left -= spent;
    if (grace_left > 0) grace_left = grace_left > spent ? grace_left - spent : 0;
  }
}

}  // namespace stride::firmware
