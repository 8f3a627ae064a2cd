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
      JointConfig defaults;  // before a JOINT_CONFIG: no clip, a soft safe damping
      defaults.kd_safe_Nmspr = 10.0;
      j.drive = DriveNode(defaults);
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
          nmt = nmt_after(c);
          for (Joint& j : joints) j.drive.on_nmt(c, nmt);
          break;
        }
        case MsgKind::kEstop:
          for (Joint& j : joints) {
            emcy(j.node, j.drive.on_estop(m.estop.reason), DriveState::kEstop);
            j.tau_Nm = 0.0;
          }
          break;
        case MsgKind::kJointConfig:
          for (Joint& j : joints) {
            if (j.node != m.id.node) continue;
            j.drive.on_config(m.joint_config);
            CanFrame f;
            if (encode(j.node, j.drive.config(), true, f) == EncodeError::kOk) out(f);
          }
          break;
        case MsgKind::kJointCommand:
          for (Joint& j : joints)
            if (j.node == m.id.node) j.drive.on_command(m.joint_command);
          break;
        case MsgKind::kSync:
          on_sync(m.sync.counter);
          break;
        default:
          break;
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

void EchoNodes::emcy(std::uint8_t node, const DriveEmcy& e, DriveState state) {
  if (!e.send) return;
  Emcy m;
  m.code = e.code;
  m.error_register = e.code == EmcyCode::kNoError ? 0 : 0x01;
  m.state = static_cast<std::uint8_t>(state);
  m.detail = e.detail;
  CanFrame f;
  if (encode(node, m, f) == EncodeError::kOk) out(f);
}

void EchoNodes::on_sync(std::uint8_t counter) {
  ++syncs;
  if (nmt != NmtState::kOperational) return;
  constexpr double dt = 0.0025;
  CanFrame f;
  for (Joint& j : joints) {
    const DriveEmcy e = j.drive.on_sync(counter, true);
    emcy(j.node, e, j.drive.state());
    double tau = j.drive.torque_demand_Nm(j.qd_radps);
    const JointConfig& cfg = j.drive.config();
    if (j.drive.configured() && std::fabs(tau) > cfg.tau_max_Nm) tau = std::copysign(cfg.tau_max_Nm, tau);
    // Toy joint: unit inertia with viscous friction; deterministic doubles.
    j.tau_Nm = tau;
    j.qd_radps += dt * (tau - 2.0 * j.qd_radps);
    j.q_rad += dt * j.qd_radps;
    JointState s;
    s.q_rad = j.q_rad;
    s.qd_radps = j.qd_radps;
    s.tau_Nm = j.tau_Nm;
    s.state = j.drive.state();
    s.flags = kJsPressureOk | (j.drive.cmd_stale() ? kJsCmdStale : 0);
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
