#pragma once
/// @file
/// FakeNodes: a test double of the robot's CAN nodes. Its 12 drives, IMU and
/// two foot sensors speak the Stride protocol over the drivers' in-process bus
/// pairs (one hub per configured bus). No physics: joints report the
/// positions/velocities set in the knobs; the drives' protocol state is the shared
/// DriveNode (drivers/drive_node.h: NMT, configuration, the torque-enable handshake,
/// commands latched at their SYNC, command timeout, e-stop; its EMCYs are sent) and
/// they echo the torque in force. step() answers whatever the firmware wrote (NMT,
/// configs, commands, SYNC). Fault knobs per node and bus (silence,
/// EMCY, bad values, bus-off, malformed frames). Used by the firmware tests and
/// by stride-jitter (--robot fake); the simulated robot is simhost's.
/// Not RT-safe to construct; step() does no heap work.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "stride/drivers/can_bus.h"
#include "stride/drivers/drive_node.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/drivers/protocol.h"
#include "stride/firmware/config.h"

namespace stride::firmware::fake {

namespace drv = stride::drivers;
namespace proto = stride::drivers::proto;

/// A CanBus decorator that can pretend to be bus-off.
class BusOffSwitch final : public drv::CanBus {
 public:
  explicit BusOffSwitch(drv::CanBus& inner) : inner_(&inner) {}
  drv::IoResult read(std::span<drv::CanFrame> out) noexcept override {
    if (off) return {drv::Status::kFault, 0, drv::kEventNone};
    return inner_->read(out);
  }
  drv::IoResult write(std::span<const drv::CanFrame> f) noexcept override {
    if (off) return {drv::Status::kFault, 0, drv::kEventNone};
    return inner_->write(f);
  }
  drv::BusStatus status() const noexcept override {
    drv::BusStatus s = inner_->status();
    if (off) s.state = drv::BusState::kBusOff;
    return s;
  }
  drv::BusCounters counters() const noexcept override { return inner_->counters(); }
  drv::Status set_filters(std::span<const drv::CanFilter> f) noexcept override {
    return inner_->set_filters(f);
  }
  void set_restart_policy(const drv::RestartPolicy& p) noexcept override { inner_->set_restart_policy(p); }
  void poll_restart() noexcept override {}
  drv::Status restart() noexcept override { return drv::Status::kOk; }
  bool wait_readable(std::int64_t t) noexcept override { return inner_->wait_readable(t); }
  const char* name() const noexcept override { return inner_->name(); }
  bool off = false;

 private:
  drv::CanBus* inner_;
};

class FakeNodes {
 public:
  explicit FakeNodes(const stride::firmware::FirmwareConfig& cfg) : cfg_(cfg) {
    for (std::size_t b = 0; b < cfg.buses.size(); ++b) {
      pairs_.add(cfg.buses[b].name, "firmware", "robot");
      firmware_side_.push_back(std::make_unique<BusOffSwitch>(pairs_.master(static_cast<int>(b))));
    }
    for (int j = 0; j < 12; ++j) q_raw[j] = 0.05 * (j % 4);
    nmt_.fill(proto::NmtState::kPreOperational);
  }
  /// The robot-side endpoint of bus b (e.g. to wait_readable() on it from a responder thread).
  drv::CanBus& robot_bus(int b) { return pairs_.robot(b); }
  std::vector<drv::CanBus*> firmware_buses() {
    std::vector<drv::CanBus*> v;
    for (auto& b : firmware_side_) v.push_back(b.get());
    return v;
  }
  BusOffSwitch& bus(int b) { return *firmware_side_[static_cast<std::size_t>(b)]; }

  /// Answers whatever the firmware wrote: NMT, configs, commands, SYNC.
  void step() noexcept {
    std::array<drv::CanFrame, 64> buf;
    for (int b = 0; b < pairs_.size(); ++b) {
      for (;;) {
        const drv::IoResult r = pairs_.robot(b).read(buf);
        for (std::uint32_t i = 0; i < r.count; ++i) handle(b, buf[i]);
        if (r.count < buf.size()) break;
      }
    }
  }

  // ---- knobs ----
  std::array<double, 12> q_raw{};
  std::array<double, 12> qd_raw{};
  std::array<bool, 12> tau_override{};
  std::array<double, 12> tau_meas{};
  std::array<double, 4> quat{1, 0, 0, 0};
  std::array<double, 3> gyro{0, 0, 0};
  std::array<double, 2> fz{380.0, 385.0};
  std::array<bool, 16> silent{};  ///< by node slot in cfg.nodes: sends nothing
  std::array<bool, 16> no_heartbeat{};
  int emcy_node = -1;         ///< node id that sends one EMCY next step
  bool send_corrupt = false;  ///< add one malformed frame per SYNC
  // ---- what the drives do (read-only for tests) ----
  std::array<proto::DriveState, 12> drive{};      ///< each drive's state after the last SYNC
  std::array<double, 12> tau_cmd{};               ///< the torque in force (0 unless kTorque)
  std::array<proto::JointControl, 12> control{};  ///< the last command's control
  std::uint64_t syncs = 0;

 private:
  void send(int bus, const drv::CanFrame& f) noexcept {
    (void)pairs_.robot(bus).write(std::span<const drv::CanFrame>(&f, 1));
  }
  int slot_of(std::uint8_t id) const noexcept {
    for (std::size_t k = 0; k < cfg_.nodes.size(); ++k)
      if (cfg_.nodes[k].id == id) return static_cast<int>(k);
    return -1;
  }
  void handle(int bus, const drv::CanFrame& f) noexcept {
    proto::Message m;
    if (proto::decode(f, m) != proto::DecodeError::kOk) return;
    switch (m.id.kind) {
      case proto::MsgKind::kNmt:
        for (std::size_t k = 0; k < cfg_.nodes.size(); ++k) {
          const auto& n = cfg_.nodes[k];
          if (n.bus != bus || (m.nmt.node != 0 && m.nmt.node != n.id)) continue;
          nmt_[k] = drv::nmt_after(m.nmt.command);
          if (n.kind == stride::firmware::NodeKind::kJoint) drives_[n.index].on_nmt(m.nmt.command, nmt_[k]);
        }
        break;
      case proto::MsgKind::kEstop:
        for (const auto& n : cfg_.nodes)
          if (n.bus == bus && n.kind == stride::firmware::NodeKind::kJoint)
            emcy(bus, n.id, drives_[n.index].on_estop(m.estop.reason), proto::DriveState::kEstop);
        break;
      case proto::MsgKind::kJointConfig: {
        const int j = proto::joint_of_node(m.id.node);
        if (j < 0) break;
        drives_[j].on_config(m.joint_config);
        drv::CanFrame ack;
        if (proto::encode(m.id.node, drives_[j].config(), true, ack) == proto::EncodeError::kOk)
          send(bus, ack);
        break;
      }
      case proto::MsgKind::kJointCommand: {
        const int j = proto::joint_of_node(m.id.node);
        if (j < 0) break;
        control[j] = m.joint_command.control;
        drives_[j].on_command(m.joint_command);
        break;
      }
      case proto::MsgKind::kSync:
        answer_sync(bus, m.sync.counter);
        break;
      default:
        break;
    }
  }
  void emcy(int bus, std::uint8_t node, const drv::DriveEmcy& e, proto::DriveState state) noexcept {
    if (!e.send) return;
    proto::Emcy m;
    m.code = e.code;
    m.error_register = e.code == proto::EmcyCode::kNoError ? 0 : 0x01;
    m.state = static_cast<std::uint8_t>(state);
    m.detail = e.detail;
    drv::CanFrame f;
    if (proto::encode(node, m, f) == proto::EncodeError::kOk) send(bus, f);
  }
  void answer_sync(int bus, std::uint8_t counter) noexcept {
    if (bus == 0) ++syncs;
    drv::CanFrame f;
    for (std::size_t k = 0; k < cfg_.nodes.size(); ++k) {
      const auto& n = cfg_.nodes[k];
      if (n.bus != bus) continue;
      const bool operational = nmt_[k] == proto::NmtState::kOperational;
      if (n.kind == stride::firmware::NodeKind::kJoint) {
        drv::DriveNode& d = drives_[n.index];
        const drv::DriveEmcy e = d.on_sync(counter, operational);
        drive[n.index] = d.state();
        tau_cmd[n.index] = d.state() == proto::DriveState::kTorque ? d.latched().tau_Nm : 0.0;
        if (!silent[k]) emcy(bus, n.id, e, d.state());
      }
      if (silent[k] || !operational) continue;
      if (n.kind == stride::firmware::NodeKind::kJoint) {
        proto::JointState s;
        s.q_rad = q_raw[n.index];
        s.qd_radps = qd_raw[n.index];
        s.tau_Nm = tau_override[n.index] ? tau_meas[n.index] : tau_cmd[n.index];
        s.state = drive[n.index];
        s.flags = proto::kJsPressureOk | (drives_[n.index].cmd_stale() ? proto::kJsCmdStale : 0);
        s.sync_counter = counter;
        if (proto::encode(n.id, s, f) == proto::EncodeError::kOk) send(bus, f);
      } else if (n.kind == stride::firmware::NodeKind::kImu) {
        proto::ImuGyro g;
        g.w_I_radps = gyro;
        g.status = proto::kImuOk;
        g.sync_counter = counter;
        if (proto::encode(g, f) == proto::EncodeError::kOk) send(bus, f);
        proto::ImuAccel a;
        a.f_I_mps2 = {0, 0, 9.81};
        a.status = proto::kImuOk;
        a.sync_counter = counter;
        if (proto::encode(a, f) == proto::EncodeError::kOk) send(bus, f);
        proto::ImuQuat q;
        q.q_WI = quat;
        if (proto::encode(q, f) == proto::EncodeError::kOk) send(bus, f);
      } else {
        proto::FootForce ff;
        ff.f_N = {0, 0, fz[n.index]};
        ff.status = proto::kFootOk;
        ff.sync_counter = counter;
        if (proto::encode(n.id, ff, f) == proto::EncodeError::kOk) send(bus, f);
        proto::FootMoment fm;
        fm.sync_counter = counter;
        fm.status = proto::kFootOk;
        if (proto::encode(n.id, fm, f) == proto::EncodeError::kOk) send(bus, f);
      }
      if (!no_heartbeat[k] && syncs % 40 == 1) {
        proto::Heartbeat hb;
        hb.state = nmt_[k];
        if (proto::encode(n.id, hb, f) == proto::EncodeError::kOk) send(bus, f);
      }
      if (emcy_node == n.id) {
        proto::Emcy e;
        e.code = proto::EmcyCode::kValveFault;
        if (proto::encode(n.id, e, f) == proto::EncodeError::kOk) send(bus, f);
        emcy_node = -1;
      }
    }
    if (send_corrupt) {
      drv::CanFrame bad;
      bad.id = 0x181;
      bad.len = 3;  // JointState has DLC 8
      send(bus, bad);
    }
  }

  const stride::firmware::FirmwareConfig& cfg_;
  std::array<proto::NmtState, 16> nmt_{};  ///< by node slot in cfg.nodes
  std::array<drv::DriveNode, 12> drives_{};
  drv::InProcessBusPairs pairs_;
  std::vector<std::unique_ptr<BusOffSwitch>> firmware_side_;
};

}  // namespace stride::firmware::fake
