#include "echo_nodes.h"

#include <cmath>

namespace stride::drivers::test {

using namespace proto;

EchoNodes::EchoNodes(const BusMap& map, int bus_index, CanBus& bus) : bus_(bus) {
  for (std::uint8_t node : kAllNodes) {
    if (map.bus_of(node) != bus_index) continue;
    if (joint_of_node(node) >= 0) {
      Joint j;
      j.node = node;
      j.q_rad = 0.01 * joint_of_node(node);
      joints.push_back(j);
    } else if (node == kImuNode) {
      has_imu = true;
    } else {
      has_foot[node == kFootLeftNode ? 0 : 1] = true;
    }
  }
}

void EchoNodes::boot() {
  CanFrame f;
  Heartbeat hb;
  hb.state = NmtState::kBootUp;
  for (std::uint8_t node : kAllNodes) {
    bool mine = false;
    for (const Joint& j : joints) mine = mine || j.node == node;
    if (node == kImuNode) mine = has_imu;
    if (node == kFootLeftNode) mine = has_foot[0];
    if (node == kFootRightNode) mine = has_foot[1];
    if (mine && encode(node, hb, f) == EncodeError::kOk) out(f);
  }
  (void)bus_.write(tx_);
  tx_.clear();
}

int EchoNodes::poll() {
  std::array<CanFrame, 64> rx;
  int handled = 0;
  for (;;) {
    const IoResult r = bus_.read(rx);
    for (std::uint32_t i = 0; i < r.count; ++i) {
      ++handled;
      Message m;
      if (decode(rx[i], m, &codec) != DecodeError::kOk) continue;
      switch (m.id.kind) {
        case MsgKind::kNmt: {
          const NmtCommand c = m.nmt.command;
          if (c == NmtCommand::kStart) nmt = NmtState::kOperational;
          else if (c == NmtCommand::kStop) nmt = NmtState::kStopped;
          else if (c == NmtCommand::kEnterPreOperational) nmt = NmtState::kPreOperational;
          else {
            nmt = NmtState::kPreOperational;
            for (Joint& j : joints) j.state = DriveState::kDisabled;
          }
          if (nmt != NmtState::kOperational)
            for (Joint& j : joints)
              if (j.state != DriveState::kEstop) j.state = DriveState::kDisabled;
          break;
        }
        case MsgKind::kEstop:
          for (Joint& j : joints) {
            j.state = DriveState::kEstop;
            j.tau_Nm = 0.0;
          }
          break;
        case MsgKind::kJointConfig:
          for (Joint& j : joints) {
            if (j.node != m.id.node) continue;
            j.config = m.joint_config;
            j.configured = true;
            CanFrame f;
            if (encode(j.node, j.config, true, f) == EncodeError::kOk) out(f);
          }
          break;
        case MsgKind::kJointCommand:
          for (Joint& j : joints)
            if (j.node == m.id.node) {
              j.pending = m.joint_command;
              j.have_pending = true;
            }
          break;
        case MsgKind::kSync: on_sync(m.sync.counter); break;
        default: break;
      }
    }
    if (r.count < rx.size()) break;
  }
  if (!tx_.empty()) {
    (void)bus_.write(tx_);
    tx_.clear();
  }
  return handled;
}

void EchoNodes::on_sync(std::uint8_t counter) {
  ++syncs;
  if (nmt != NmtState::kOperational) return;
  constexpr double dt = 0.0025;
  CanFrame f;
  for (Joint& j : joints) {
    const bool fresh = j.have_pending && j.pending.sync_counter == counter;
    if (fresh) {
      j.stale = 0;
      const JointControl c = j.pending.control;
      if (j.state == DriveState::kEstop) {
      } else if (c == JointControl::kDisable) {
        j.state = DriveState::kDisabled;
      } else if (c == JointControl::kEnableRequest) {
        if (j.state == DriveState::kDisabled && j.configured) j.state = DriveState::kEnabled;
      } else if (c == JointControl::kTorque) {
        if (j.state == DriveState::kEnabled || j.state == DriveState::kTorque || j.state == DriveState::kDamping)
          j.state = DriveState::kTorque;
      } else if (c == JointControl::kDamping) {
        if (j.state != DriveState::kDisabled && j.state != DriveState::kFault) j.state = DriveState::kDamping;
      }
    } else if (j.state == DriveState::kTorque && ++j.stale >= (j.configured ? j.config.cmd_timeout_syncs : 2)) {
      j.state = DriveState::kDamping;
    }
    j.have_pending = false;
    double tau = 0.0;
    if (j.state == DriveState::kTorque) {
      tau = j.pending.tau_Nm;
      if (j.configured && std::fabs(tau) > j.config.tau_max_Nm) tau = std::copysign(j.config.tau_max_Nm, tau);
    } else if (j.state == DriveState::kDamping) {
      tau = -(j.configured ? j.config.kd_safe_Nmspr : 10.0) * j.qd_radps;
    }
    // Toy joint: unit inertia with viscous friction; deterministic doubles.
    j.tau_Nm = tau;
    j.qd_radps += dt * (tau - 2.0 * j.qd_radps);
    j.q_rad += dt * j.qd_radps;
    JointState s;
    s.q_rad = j.q_rad;
    s.qd_radps = j.qd_radps;
    s.tau_Nm = j.tau_Nm;
    s.state = j.state;
    s.flags = kJsPressureOk;
    s.sync_counter = counter;
    if (encode(j.node, s, f) == EncodeError::kOk) out(f);
  }
  if (has_imu) {
    const double t = static_cast<double>(syncs) * dt;
    ImuGyro g;
    g.w_I_radps = {0.01 * std::sin(t), 0.02, -0.01};
    g.status = kImuOk;
    g.sync_counter = counter;
    ImuAccel a;
    a.f_I_mps2 = {0.1, -0.05, 9.81};
    a.status = kImuOk;
    a.sync_counter = counter;
    ImuQuat q;
    const double h = 0.05 * std::sin(t);
    q.q_WI = {std::cos(h), 0.0, 0.0, std::sin(h)};
    if (encode(g, f) == EncodeError::kOk) out(f);
    if (encode(a, f) == EncodeError::kOk) out(f);
    if (encode(q, f) == EncodeError::kOk) out(f);
  }
  for (int s = 0; s < 2; ++s) {
    if (!has_foot[static_cast<std::size_t>(s)]) continue;
    FootForce ff;
    ff.f_N = {1.0, -2.0, 380.0 + 10.0 * s};
    ff.status = kFootOk | kFootContact;
    ff.sync_counter = counter;
    FootMoment fm;
    fm.tau_Nm = {0.5, -0.25, 0.0};
    fm.status = kFootOk;
    fm.sync_counter = counter;
    if (encode(foot_node(s), ff, f) == EncodeError::kOk) out(f);
    if (encode(foot_node(s), fm, f) == EncodeError::kOk) out(f);
  }
}

}  // namespace stride::drivers::test
