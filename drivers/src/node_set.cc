// MasterNodeSet: master-side lifecycle, freshness and commands (see node_set.h).
#include "stride/drivers/node_set.h"

namespace stride::drivers {

using namespace proto;

const char* to_string(SetPhase p) noexcept {
  switch (p) {
    case SetPhase::kUnconfigured: return "unconfigured";
    case SetPhase::kConfiguring: return "configuring";
    case SetPhase::kInactive: return "inactive";
    case SetPhase::kStarting: return "starting";
    case SetPhase::kEnabling: return "enabling";
    case SetPhase::kActive: return "active";
    case SetPhase::kFault: return "fault";
    case SetPhase::kEstop: return "estop";
  }
  return "?";
}

MasterNodeSet::MasterNodeSet(const BusMap& map, std::span<CanBus* const> buses, const NodeSetOptions& opt)
    : map_(map), opt_(opt) {
  for (std::size_t b = 0; b < buses.size() && b < buses_.size(); ++b) buses_[b] = buses[b];
}

void MasterNodeSet::configure() noexcept { requested_ = SetPhase::kConfiguring; }
void MasterNodeSet::activate() noexcept { requested_ = SetPhase::kStarting; }
void MasterNodeSet::deactivate() noexcept { requested_ = SetPhase::kInactive; }
void MasterNodeSet::estop(std::uint8_t reason) noexcept {
  estop_req_ = true;
  estop_reason_ = reason;
}
void MasterNodeSet::clear_fault() noexcept {
  if (phase_ == SetPhase::kFault) requested_ = SetPhase::kInactive;
}

bool MasterNodeSet::all_fresh() const noexcept {
  for (const NodeHealth& h : health_)
    if (!h.fresh) return false;
  return true;
}

bool MasterNodeSet::cycle_complete() const noexcept {
  for (int i = 0; i < kNumNodes; ++i)
    if (got_mask_[static_cast<std::size_t>(i)] != cyclic_mask(kAllNodes[static_cast<std::size_t>(i)])) return false;
  return true;
}

void MasterNodeSet::read(std::int64_t now_ns) noexcept {
  rx_log_n_ = 0;
  bus_off_mask_ = 0;
  for (int b = 0; b < map_.num_buses; ++b) {
    CanBus* bus = buses_[static_cast<std::size_t>(b)];
    if (bus == nullptr) continue;
    for (int guard = 0; guard < 8; ++guard) {  // bounded: at most 8 batches per bus per cycle
      const IoResult r = bus->read(rx_);
      for (std::uint32_t i = 0; i < r.count; ++i) handle(rx_[i], now_ns);
      if (bus->status().state == BusState::kBusOff) bus_off_mask_ |= 1u << b;
      if (r.count < rx_.size()) break;
    }
  }
}

void MasterNodeSet::handle(const CanFrame& f, std::int64_t now_ns) noexcept {
  if (rx_log_n_ < rx_log_.size()) rx_log_[rx_log_n_++] = f;
  Message m;
  const DecodeError e = decode(f, m, &codec_);
  const MsgId id = e == DecodeError::kOk ? m.id : classify(f.id);
  const int ni = id.node != 0 ? node_index(id.node) : -1;
  if (e != DecodeError::kOk) {
    if (ni >= 0) ++health_[static_cast<std::size_t>(ni)].rx_rejected;
    return;
  }
  if (ni < 0) return;  // NMT / SYNC / e-stop from another master: ignored
  NodeHealth& h = health_[static_cast<std::size_t>(ni)];
  ++h.rx_ok;
  h.last_rx_ns = now_ns;
  std::uint8_t& got = got_mask_[static_cast<std::size_t>(ni)];
  switch (m.id.kind) {
    case MsgKind::kJointState: {
      const int j = joint_of_node(m.id.node);
      sample_.joints[static_cast<std::size_t>(j)] = m.joint_state;
      if (m.joint_state.sync_counter == sync_counter_) got |= 1;
      break;
    }
    case MsgKind::kJointConfigAck: {
      const JointConfig& c = m.joint_config;
      const JointConfig& want = opt_.joint_config;
      CanFrame a, b;
      JointConfig w = want;
      w.config_id = config_id_;
      if (encode(m.id.node, c, true, a) == EncodeError::kOk && encode(m.id.node, w, true, b) == EncodeError::kOk &&
          same_frame(a, b))
        h.config_acked = true;
      break;
    }
    case MsgKind::kImuGyro:
      sample_.imu_gyro = m.imu_gyro;
      if (m.imu_gyro.sync_counter == sync_counter_) got |= 1;
      break;
    case MsgKind::kImuAccel:
      sample_.imu_accel = m.imu_accel;
      if (m.imu_accel.sync_counter == sync_counter_) got |= 2;
      break;
    case MsgKind::kImuQuat:
      sample_.imu_quat = m.imu_quat;
      got |= 4;  // no counter in the frame: arrival after our SYNC is its freshness
      break;
    case MsgKind::kFootForce: {
      const int s = m.id.node == kFootLeftNode ? 0 : 1;
      sample_.foot_force[static_cast<std::size_t>(s)] = m.foot_force;
      if (m.foot_force.sync_counter == sync_counter_) got |= 1;
      break;
    }
    case MsgKind::kFootMoment: {
      const int s = m.id.node == kFootLeftNode ? 0 : 1;
      sample_.foot_moment[static_cast<std::size_t>(s)] = m.foot_moment;
      if (m.foot_moment.sync_counter == sync_counter_) got |= 2;
      break;
    }
    case MsgKind::kHeartbeat: h.nmt = m.heartbeat.state; break;
    case MsgKind::kEmcy:
      if (m.emcy.code != EmcyCode::kNoError) {
        ++h.emcy_count;
        h.last_emcy = m.emcy.code;
      }
      break;
    default: break;
  }
}

void MasterNodeSet::send(int bus, const CanFrame& f) noexcept {
  if (bus < 0 || bus >= map_.num_buses) return;
  auto& n = tx_n_[static_cast<std::size_t>(bus)];
  if (n >= tx_[0].size()) {
    ++tx_failures_;
    return;
  }
  tx_[static_cast<std::size_t>(bus)][n++] = f;
}

void MasterNodeSet::flush() noexcept {
  for (int b = 0; b < map_.num_buses; ++b) {
    auto& n = tx_n_[static_cast<std::size_t>(b)];
    CanBus* bus = buses_[static_cast<std::size_t>(b)];
    if (n > 0 && bus != nullptr) {
      const IoResult r = bus->write(std::span<const CanFrame>(tx_[static_cast<std::size_t>(b)].data(), n));
      tx_failures_ += n - r.count;
    }
    n = 0;
  }
}

void MasterNodeSet::write(std::span<const double, kNumJoints> tau_Nm, bool torque_on) noexcept {
  // 1. Freshness of the cycle just read (answers to the last SYNC).
  const bool cyclic_expected = phase_ == SetPhase::kStarting || phase_ == SetPhase::kEnabling ||
                               phase_ == SetPhase::kActive || phase_ == SetPhase::kFault;
  bool all_fresh_now = true;
  bool any_fault = false;
  for (int i = 0; i < kNumNodes; ++i) {
    NodeHealth& h = health_[static_cast<std::size_t>(i)];
    const std::uint8_t node = kAllNodes[static_cast<std::size_t>(i)];
    const bool fresh = sync_counter_ != 0 && got_mask_[static_cast<std::size_t>(i)] == cyclic_mask(node);
    h.fresh = fresh;
    if (cyclic_expected && !fresh) {
      ++h.stale_cycles;
      ++h.consecutive_stale;
    } else {
      h.consecutive_stale = 0;
    }
    if (!fresh) all_fresh_now = false;
    if (phase_ == SetPhase::kActive && h.consecutive_stale >= opt_.stale_limit_cycles) any_fault = true;
    got_mask_[static_cast<std::size_t>(i)] = 0;
  }
  bool all_enabled = true;
  for (const JointState& js : sample_.joints) {
    if (js.state == DriveState::kFault && (phase_ == SetPhase::kEnabling || phase_ == SetPhase::kActive))
      any_fault = true;
    if (js.state != DriveState::kEnabled && js.state != DriveState::kTorque) all_enabled = false;
  }
  if (bus_off_mask_ != 0 && phase_ == SetPhase::kActive) any_fault = true;

  // 2. Lifecycle.
  const SetPhase before = phase_;
  if (estop_req_) {
    phase_ = SetPhase::kEstop;
  } else if (phase_ != SetPhase::kEstop) {
    if (any_fault) phase_ = SetPhase::kFault;
    switch (requested_) {
      case SetPhase::kConfiguring:
        if (phase_ != SetPhase::kFault) phase_ = SetPhase::kConfiguring;
        for (NodeHealth& h : health_) h.config_acked = false;
        requested_ = SetPhase::kUnconfigured;
        break;
      case SetPhase::kStarting:
        if (phase_ == SetPhase::kInactive) phase_ = SetPhase::kStarting;
        requested_ = SetPhase::kUnconfigured;
        break;
      case SetPhase::kInactive:
        if (phase_ != SetPhase::kUnconfigured && phase_ != SetPhase::kConfiguring) phase_ = SetPhase::kInactive;
        requested_ = SetPhase::kUnconfigured;
        break;
      default: break;
    }
    if (phase_ == SetPhase::kConfiguring) {
      bool acked = true;
      for (int j = 0; j < kNumJoints; ++j)
        if (!health_[static_cast<std::size_t>(node_index(joint_node(j)))].config_acked) acked = false;
      if (acked && phase_cycles_ > 0) phase_ = SetPhase::kInactive;
    } else if (phase_ == SetPhase::kStarting && all_fresh_now) {
      phase_ = SetPhase::kEnabling;
    } else if (phase_ == SetPhase::kEnabling) {
      enabled_cycles_ = all_enabled ? enabled_cycles_ + 1 : 0;
      if (enabled_cycles_ >= opt_.enable_confirm_cycles) phase_ = SetPhase::kActive;
    }
  }
  if (phase_ != before) {
    first_in_phase_ = true;
    phase_cycles_ = 0;
    enabled_cycles_ = 0;
  }

  // 3. Frames of this cycle, per bus: NMT / config / e-stop, commands, then SYNC.
  const std::uint8_t next_sync = next_sync_counter(sync_counter_);
  CanFrame f;
  if (phase_ == SetPhase::kEstop && first_in_phase_) {
    Estop es;
    es.reason = estop_reason_;
    if (encode(es, f) == EncodeError::kOk)
      for (int b = 0; b < map_.num_buses; ++b) send(b, f);
  }
  if (first_in_phase_ && (phase_ == SetPhase::kConfiguring || phase_ == SetPhase::kStarting)) {
    Nmt n;
    n.command = phase_ == SetPhase::kConfiguring ? NmtCommand::kEnterPreOperational : NmtCommand::kStart;
    n.node = 0;
    if (encode(n, f) == EncodeError::kOk)
      for (int b = 0; b < map_.num_buses; ++b) send(b, f);
  }
  if (phase_ == SetPhase::kConfiguring && phase_cycles_ % opt_.config_resend_cycles == 0) {
    JointConfig c = opt_.joint_config;
    c.config_id = config_id_;
    for (int j = 0; j < kNumJoints; ++j) {
      const std::uint8_t node = joint_node(j);
      if (health_[static_cast<std::size_t>(node_index(node))].config_acked) continue;
      if (encode(node, c, false, f) == EncodeError::kOk) send(map_.bus_of(node), f);
    }
  }
  const bool commands = phase_ == SetPhase::kStarting || phase_ == SetPhase::kEnabling ||
                        phase_ == SetPhase::kActive || phase_ == SetPhase::kFault ||
                        phase_ == SetPhase::kInactive;
  if (commands && phase_ != SetPhase::kEstop) {
    for (int j = 0; j < kNumJoints; ++j) {
      JointCommand c;
      c.sync_counter = next_sync;
      switch (phase_) {
        case SetPhase::kEnabling: c.control = JointControl::kEnableRequest; break;
        case SetPhase::kActive:
          c.control = torque_on ? JointControl::kTorque : JointControl::kDamping;
          c.tau_Nm = torque_on ? tau_Nm[static_cast<std::size_t>(j)] : 0.0;
          c.q_des_rad = sample_.joints[static_cast<std::size_t>(j)].q_rad;
          break;
        case SetPhase::kFault: c.control = JointControl::kDamping; break;
        default: c.control = JointControl::kDisable; break;
      }
      if (encode(joint_node(j), c, f) != EncodeError::kOk) {
        // A non-representable torque (NaN, too big) becomes the safe command and a fault.
        c.control = JointControl::kDamping;
        c.tau_Nm = 0.0;
        c.q_des_rad = 0.0;
        if (phase_ == SetPhase::kActive) phase_ = SetPhase::kFault;
        if (encode(joint_node(j), c, f) != EncodeError::kOk) continue;
      }
      send(map_.bus_of(joint_node(j)), f);
    }
  }
  Sync s;
  s.counter = next_sync;
  if (encode(s, f) == EncodeError::kOk)
    for (int b = 0; b < map_.num_buses; ++b) send(b, f);
  sync_counter_ = next_sync;
  sample_.sync_counter = next_sync;
  flush();
  first_in_phase_ = false;
  estop_req_ = false;
  ++phase_cycles_;
}

}  // namespace stride::drivers
