#include "stride/simhost/nodes.h"

#include <algorithm>
#include <cmath>

#include "stride/core/model/robot_indices.h"
#include "stride/core/model/robot_params.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

using namespace stride::drivers;
using namespace stride::drivers::proto;
namespace cm = stride::core::model;

static_assert(proto::kNumJoints == cm::kNumActuators, "one drive per actuator");

namespace {

// Saturates a physical value to what its int16 field can carry (the sensor clips).
double sat(double v, double scale, bool& saturated) {
  const double lim = 32767.0 * scale;
  if (!std::isfinite(v)) {
    saturated = true;
    return 0.0;
  }
  if (v > lim || v < -lim) {
    saturated = true;
    return v > 0 ? lim : -lim;
  }
  return v;
}

}  // namespace

NodeEmulator::NodeEmulator(World& world, const BusMap& map, std::span<CanBus* const> buses,
                           const NodeOptions& options)
    : world_(world), map_(map), opt_(options) {
  for (std::size_t b = 0; b < buses.size() && b < buses_.size(); ++b) buses_[b] = buses[b];
  for (int i = 0; i < kNumNodes; ++i) {
    nodes_[i].id = kAllNodes[i];
    nodes_[i].bus = map.bus_of(kAllNodes[i]);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (opt_.tau_rating_Nm[j] <= 0.0) {
      const bool knee = j == cm::kActLeftKnee || j == cm::kActRightKnee;
      const bool yaw = j == cm::kActLeftHipZ || j == cm::kActRightHipZ;
      opt_.tau_rating_Nm[j] = j >= cm::kNumLegJoints ? cm::kFootTorqueLimit_Nm
                              : knee                 ? cm::kKneeTorqueLimit_Nm
                              : yaw                  ? cm::kHipYawTorqueLimit_Nm
                                                     : cm::kHipTorqueLimit_Nm;
    }
    drives_[j].config.tau_max_Nm = opt_.tau_rating_Nm[j];
    drives_[j].config.kd_safe_Nmspr = 20.0;
  }
  for (auto& v : tx_) v.reserve(64);
  faults_.reserve(16);
  heartbeat_steps_ = std::llround(kHeartbeatPeriod_ms * 1e-3 / world_.step_s());
  next_heartbeat_step_ = heartbeat_steps_;
}

void NodeEmulator::boot() {
  for (int i = 0; i < kNumNodes; ++i) {
    nodes_[i].nmt = NmtState::kBootUp;
    heartbeat(i);
    nodes_[i].nmt = NmtState::kPreOperational;  // CiA 301: boot-up then pre-operational
  }
  flush();
}

void NodeEmulator::addFault(const NodeFault& fault) {
  faults_.push_back(fault);
  updateFaults();
}

void NodeEmulator::updateFaults() {
  const double t = world_.time_s();
  std::array<bool, kNumNodes> was_sensor_fault{};
  for (int i = 0; i < kNumNodes; ++i) was_sensor_fault[i] = nodes_[i].sensor_fault;
  for (Node& n : nodes_) n.silent = n.sensor_fault = false;
  std::array<bool, kNumJoints> drive_fault{};
  for (const NodeFault& f : faults_) {
    if (t < f.t_start_s || t >= f.t_start_s + f.duration_s) continue;
    const int ni = node_index(f.node);
    if (ni < 0) continue;
    switch (f.kind) {
      case NodeFault::Kind::kSilent: nodes_[ni].silent = true; break;
      case NodeFault::Kind::kSensorFault: nodes_[ni].sensor_fault = true; break;
      case NodeFault::Kind::kDriveFault:
        if (joint_of_node(f.node) >= 0) drive_fault[joint_of_node(f.node)] = true;
        break;
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    Drive& d = drives_[j];
    const int ni = node_index(joint_node(j));
    if (drive_fault[j] && !d.fault_active && d.state != DriveState::kEstop) {
      d.state = DriveState::kFault;
      emcy(ni, EmcyCode::kValveFault, static_cast<std::uint32_t>(j));
    }
    d.fault_active = drive_fault[j];
  }
  for (int i = 0; i < kNumNodes; ++i) {
    if (nodes_[i].sensor_fault && !was_sensor_fault[i]) emcy(i, EmcyCode::kSensorFault);
    if (!nodes_[i].sensor_fault && was_sensor_fault[i]) emcy(i, EmcyCode::kNoError);
  }
}

void NodeEmulator::send(int ni, const CanFrame& f) {
  const Node& n = nodes_[ni];
  if (n.silent || n.bus < 0) return;
  tx_[n.bus].push_back(f);
}

void NodeEmulator::emcy(int ni, EmcyCode code, std::uint32_t detail) {
  Emcy e;
  e.code = code;
  e.error_register = code == EmcyCode::kNoError ? 0 : 0x01;  // 1001h bit 0: generic error
  const int j = joint_of_node(nodes_[ni].id);
  e.state = j >= 0 ? static_cast<std::uint8_t>(drives_[j].state) : static_cast<std::uint8_t>(nodes_[ni].nmt);
  e.detail = detail;
  CanFrame f;
  if (encode(nodes_[ni].id, e, f) == EncodeError::kOk) {
    send(ni, f);
    if (!nodes_[ni].silent) ++emcy_count_;
  }
}

void NodeEmulator::heartbeat(int ni) {
  Heartbeat hb;
  hb.state = nodes_[ni].nmt;
  CanFrame f;
  if (encode(nodes_[ni].id, hb, f) == EncodeError::kOk) send(ni, f);
}

void NodeEmulator::nmtCommand(int ni, NmtCommand c) {
  Node& n = nodes_[ni];
  const int j = joint_of_node(n.id);
  switch (c) {
    case NmtCommand::kStart: n.nmt = NmtState::kOperational; break;
    case NmtCommand::kStop: n.nmt = NmtState::kStopped; break;
    case NmtCommand::kEnterPreOperational: n.nmt = NmtState::kPreOperational; break;
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      n.nmt = NmtState::kBootUp;
      heartbeat(ni);
      n.nmt = NmtState::kPreOperational;
      if (j >= 0) {
        Drive& d = drives_[j];
        if (c == NmtCommand::kResetNode) {
          d = Drive{};
          d.config.tau_max_Nm = opt_.tau_rating_Nm[j];
          d.config.kd_safe_Nmspr = 20.0;
        }
      }
      break;
  }
  if (j >= 0 && n.nmt != NmtState::kOperational) {
    Drive& d = drives_[j];
    if (d.state != DriveState::kEstop && d.state != DriveState::kFault) d.state = DriveState::kDisabled;
    d.have_pending = false;
  }
}

void NodeEmulator::handle(int bus, const CanFrame& f) {
  Message m;
  if (decode(f, m, &codec_) != DecodeError::kOk) return;  // a real node drops bad frames
  const auto on_this_bus = [&](int ni) { return nodes_[ni].bus == bus && !nodes_[ni].silent; };
  switch (m.id.kind) {
    case MsgKind::kNmt:
      if (m.nmt.node == 0)
        bus_stopped_[bus] = m.nmt.command == NmtCommand::kStop || m.nmt.command == NmtCommand::kResetNode;
      for (int i = 0; i < kNumNodes; ++i)
        if (on_this_bus(i) && (m.nmt.node == 0 || m.nmt.node == nodes_[i].id)) nmtCommand(i, m.nmt.command);
      break;
    case MsgKind::kEstop:
      for (int i = 0; i < kNumNodes; ++i) {
        if (!on_this_bus(i)) continue;
        const int j = joint_of_node(nodes_[i].id);
        if (j < 0 || drives_[j].state == DriveState::kEstop) continue;
        drives_[j].state = DriveState::kEstop;
        drives_[j].tau_target_Nm = 0.0;
        emcy(i, EmcyCode::kEstopReceived, m.estop.reason);
      }
      break;
    case MsgKind::kJointConfig: {
      const int ni = node_index(m.id.node);
      const int j = joint_of_node(m.id.node);
      if (ni < 0 || j < 0 || !on_this_bus(ni)) break;
      Drive& d = drives_[j];
      d.config = m.joint_config;
      d.configured = true;
      CanFrame ack;
      if (encode(m.id.node, d.config, true, ack) == EncodeError::kOk) send(ni, ack);
      break;
    }
    case MsgKind::kJointCommand: {
      const int ni = node_index(m.id.node);
      const int j = joint_of_node(m.id.node);
      if (ni < 0 || j < 0 || !on_this_bus(ni)) break;
      drives_[j].pending = m.joint_command;
      drives_[j].have_pending = true;
      break;
    }
    case MsgKind::kSync: onSync(bus, m.sync.counter); break;
    default: break;  // other masters' or nodes' frames
  }
}

bool NodeEmulator::masterStopped() const {
  bool any = false;
  for (int b = 0; b < map_.num_buses; ++b) {
    if (buses_[b] == nullptr) continue;
    if (!bus_stopped_[b]) return false;
    any = true;
  }
  return any;
}

bool NodeEmulator::syncSeenOnAllBuses() const {
  for (int b = 0; b < map_.num_buses; ++b)
    if (buses_[b] != nullptr && bus_sync_[b] != last_sync_) return false;
  return true;
}

void NodeEmulator::onSync(int bus, std::uint8_t counter) {
  // One sample per SYNC period, whatever order the buses deliver their SYNCs in (a
  // torque latched on one bus must not change what another bus's sensors report).
  bus_sync_[bus] = counter;
  last_sync_t_s_ = world_.time_s();
  if (sampled_counter_ != counter || counter == 0) {
    sample_ = world_.truth();
    sampled_counter_ = counter;
  }
  const GroundTruth& g = sample_;
  CanFrame f;
  for (int ni = 0; ni < kNumNodes; ++ni) {
    Node& n = nodes_[ni];
    if (n.bus != bus || n.silent) continue;
    const int j = joint_of_node(n.id);
    if (j >= 0) {
      Drive& d = drives_[j];
      // 1. Latch the command meant for this SYNC.
      const bool fresh = n.nmt == NmtState::kOperational && d.have_pending && d.pending.sync_counter == counter;
      d.cmd_stale = !fresh;
      if (fresh) {
        d.stale = 0;
        d.latched = d.pending;
        const JointControl c = d.pending.control;
        if (d.state == DriveState::kEstop) {
        } else if (d.state == DriveState::kFault) {
          if (c == JointControl::kDisable && !d.fault_active) {
            d.state = DriveState::kDisabled;
            emcy(ni, EmcyCode::kNoError);  // error reset
          }
        } else if (c == JointControl::kDisable) {
          d.state = DriveState::kDisabled;
        } else if (c == JointControl::kEnableRequest) {
          if (d.state == DriveState::kDisabled) {
            if (d.configured) {
              d.state = DriveState::kEnabled;
            } else {
              emcy(ni, EmcyCode::kEnableRefused);
            }
          }
        } else if (c == JointControl::kTorque) {
          if (d.state == DriveState::kEnabled || d.state == DriveState::kTorque || d.state == DriveState::kDamping) {
            d.state = DriveState::kTorque;
            d.rejected_reported = false;
          } else if (!d.rejected_reported) {
            emcy(ni, EmcyCode::kCommandRejected);
            d.rejected_reported = true;
          }
        } else if (c == JointControl::kDamping) {
          if (d.state != DriveState::kDisabled) d.state = DriveState::kDamping;
        }
      } else if (d.state == DriveState::kTorque) {
        const int limit = d.configured ? std::max<int>(1, d.config.cmd_timeout_syncs) : 2;
        if (++d.stale >= limit) {
          d.state = DriveState::kDamping;
          emcy(ni, EmcyCode::kRpdoTimeout, static_cast<std::uint32_t>(d.stale));
        }
      }
      d.have_pending = false;
      // 2. The torque it will produce from now on.
      const bool leg = j < cm::kNumLegJoints;
      const double qd = leg ? g.u[cm::u_of_actuator(j)] : 0.0;
      const double tau_max = std::min(d.config.tau_max_Nm > 0 ? d.config.tau_max_Nm : opt_.tau_rating_Nm[j],
                                      opt_.tau_rating_Nm[j]);
      double tau = 0.0;
      if (d.state == DriveState::kTorque) tau = d.latched.tau_Nm;  // held while stale
      else if (d.state == DriveState::kDamping) tau = -d.config.kd_safe_Nmspr * qd;
      d.saturated = std::fabs(tau) > tau_max;
      d.tau_target_Nm = std::clamp(tau, -tau_max, tau_max);
      // 3. Sample and report (the values at this SYNC).
      if (n.nmt != NmtState::kOperational) continue;
      JointState s;
      bool clipped = false;
      s.q_rad = leg ? sat(g.q[cm::u_of_actuator(j) + 1], kScaleAngle_rad, clipped) : 0.0;
      s.qd_radps = sat(qd, kScaleJointVel_radps, clipped);
      s.tau_Nm = sat(leg ? tau_actual_[j] : g.tau_applied[j], kScaleTorque_Nm, clipped);
      s.state = d.state;
      s.flags = kJsPressureOk | (d.saturated ? kJsSaturated : 0) | (d.cmd_stale ? kJsCmdStale : 0);
      s.sync_counter = counter;
      if (encode(n.id, s, f) == EncodeError::kOk) send(ni, f);
    } else if (n.nmt == NmtState::kOperational && n.id == kImuNode) {
      bool clipped = false;
      ImuGyro gy;
      ImuAccel ac;
      ImuQuat qu;
      for (int i = 0; i < 3; ++i) {
        gy.w_I_radps[i] = sat(g.omega_T_radps[i], kScaleGyro_radps, clipped);
        ac.f_I_mps2[i] = sat(g.f_T_imu_mps2[i], kScaleAccel_mps2, clipped);
      }
      for (int i = 0; i < 4; ++i) qu.q_WI[i] = g.quat_WT[i];
      if (qu.q_WI[0] < 0)  // same rotation; keep w >= 0 (the int16 field carries 1.0 exactly)
        for (double& c : qu.q_WI) c = -c;
      const std::uint8_t st = (n.sensor_fault ? 0 : kImuOk) | (clipped ? kImuSaturated : 0);
      gy.status = ac.status = st;
      gy.sync_counter = ac.sync_counter = counter;
      if (encode(gy, f) == EncodeError::kOk) send(ni, f);
      if (encode(ac, f) == EncodeError::kOk) send(ni, f);
      if (encode(qu, f) == EncodeError::kOk) send(ni, f);
    } else if (n.nmt == NmtState::kOperational) {
      const int side = n.id == kFootLeftNode ? 0 : 1;
      const FootTruth& ft = g.foot[side];
      bool clipped = false;
      FootForce ff;
      FootMoment fm;
      for (int i = 0; i < 3; ++i) {
        ff.f_N[i] = sat(ft.f_W_N[i], kScaleForce_N, clipped);
        fm.tau_Nm[i] = sat(ft.tau_W_Nm[i], kScaleMoment_Nm, clipped);
      }
      const std::uint8_t st = (n.sensor_fault ? 0 : kFootOk) | (clipped ? kFootSaturated : 0) |
                              (ft.f_W_N[2] > opt_.foot_contact_threshold_N ? kFootContact : 0);
      ff.status = fm.status = st;
      ff.sync_counter = fm.sync_counter = counter;
      if (encode(n.id, ff, f) == EncodeError::kOk) send(ni, f);
      if (encode(n.id, fm, f) == EncodeError::kOk) send(ni, f);
    }
  }
}

int NodeEmulator::poll() {
  updateFaults();
  int periods = 0;
  for (int b = 0; b < map_.num_buses; ++b) {
    CanBus* bus = buses_[b];
    if (bus == nullptr) continue;
    for (int guard = 0; guard < 64; ++guard) {
      const IoResult r = bus->read(rx_);
      for (std::uint32_t i = 0; i < r.count; ++i) {
        const CanFrame& f = rx_[i];
        if (tap_) tap_(FrameEvent{world_.time_s(), b, false, f});
        if (f.id == kCobSync && f.len == 1 && f.flags == 0 && f.data[0] != last_sync_ && f.data[0] >= 1 &&
            f.data[0] <= kSyncCounterMax) {
          const int delta = last_sync_ == 0 ? 1 : (f.data[0] - last_sync_ + kSyncCounterMax) % kSyncCounterMax;
          // More than half the counter range ahead = an older SYNC still queued on another
          // bus (buses are read one after the other): not a new period.
          if (delta <= kSyncCounterMax / 2) {
            periods += delta;
            syncs_ += static_cast<std::uint64_t>(delta);
            last_sync_ = f.data[0];
          }
        }
        handle(b, f);
      }
      if (r.count < rx_.size()) break;
    }
  }
  if (opt_.actuator_lag_s <= 0)  // no lag: the latched torque acts from this SYNC on
    for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] = drives_[j].tau_target_Nm;
  applyTorques();
  flush();
  return periods;
}

void NodeEmulator::applyTorques() { world_.setActuatorTorques(tau_actual_); }

void NodeEmulator::updateTargets() {
  const double h = world_.step_s();
  const double alpha = opt_.actuator_lag_s > 0 ? 1.0 - std::exp(-h / opt_.actuator_lag_s) : 1.0;
  for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] += alpha * (drives_[j].tau_target_Nm - tau_actual_[j]);
  if (alpha == 1.0)
    for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] = drives_[j].tau_target_Nm;
}

void NodeEmulator::advanceSteps(std::int64_t n) {
  const GroundTruth* g = nullptr;
  for (std::int64_t i = 0; i < n; ++i) {
    // Damping drives follow the velocity within the period (the drive's own loop).
    bool damping = false;
    for (int j = 0; j < cm::kNumLegJoints; ++j) damping |= drives_[j].state == DriveState::kDamping;
    if (damping) {
      g = &world_.truth();
      for (int j = 0; j < cm::kNumLegJoints; ++j)
        if (drives_[j].state == DriveState::kDamping)
          drives_[j].tau_target_Nm = std::clamp(-drives_[j].config.kd_safe_Nmspr * g->u[cm::u_of_actuator(j)],
                                                -opt_.tau_rating_Nm[j], opt_.tau_rating_Nm[j]);
    }
    updateTargets();
    applyTorques();
    world_.step(1);
    syncLossCheck();
    const std::int64_t steps = std::llround(world_.time_s() / world_.step_s());
    if (!external_heartbeat_clock_ && steps >= next_heartbeat_step_) {
      next_heartbeat_step_ += heartbeat_steps_;
      updateFaults();
      for (int ni = 0; ni < kNumNodes; ++ni) heartbeat(ni);
      flush();
    }
  }
}

void NodeEmulator::syncLossCheck() {
  // PROTOCOL.md section 4: a drive that saw no SYNC for the consumer time drops to damping
  // (EMCY 0x8130). Only real-time runs get here: in lockstep the world advances per SYNC.
  if (last_sync_t_s_ < 0.0 || world_.time_s() - last_sync_t_s_ <= kHeartbeatTimeout_ms * 1e-3 + 1e-9) return;
  bool any = false;
  for (int j = 0; j < kNumJoints; ++j) {
    Drive& d = drives_[j];
    const int ni = node_index(joint_node(j));
    if (d.state != DriveState::kTorque || nodes_[ni].silent) continue;
    d.state = DriveState::kDamping;
    emcy(ni, EmcyCode::kHeartbeatLost, static_cast<std::uint32_t>(j));
    any = true;
  }
  if (any) flush();
}

void NodeEmulator::serviceHeartbeats(double t_s) {
  if (!external_heartbeat_clock_) {
    external_heartbeat_clock_ = true;
    next_heartbeat_s_ = t_s + kHeartbeatPeriod_ms * 1e-3;
    return;
  }
  if (t_s + 1e-9 < next_heartbeat_s_) return;
  next_heartbeat_s_ += kHeartbeatPeriod_ms * 1e-3;
  if (next_heartbeat_s_ <= t_s) next_heartbeat_s_ = t_s + kHeartbeatPeriod_ms * 1e-3;
  updateFaults();
  // Queued, not sent: they go out with the next poll(), ahead of that SYNC's answers, so a
  // lockstep master reads them in a fixed cycle (not whenever the integration ends).
  for (int ni = 0; ni < kNumNodes; ++ni) heartbeat(ni);
}

void NodeEmulator::advancePeriod() {
  advanceSteps(std::llround(stride::tables::kControlPeriod_s / world_.step_s()));
}

void NodeEmulator::flush() {
  for (int b = 0; b < map_.num_buses; ++b) {
    auto& v = tx_[b];
    if (v.empty() || buses_[b] == nullptr) {
      v.clear();
      continue;
    }
    if (tap_)
      for (const CanFrame& f : v) tap_(FrameEvent{world_.time_s(), b, true, f});
    (void)buses_[b]->write(std::span<const CanFrame>(v.data(), v.size()));
    v.clear();
  }
}

}  // namespace stride::simhost
