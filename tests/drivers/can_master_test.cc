// The one master of the protocol (firmware::CanRobotIo) against the echo nodes, whose
// drives run the shared node-side state machine (drive_node.h), over in-process buses
// (deterministic, single thread): configuration and NMT start, the torque-enable
// handshake, damping, disable, e-stop, stale nodes held, and an allocation-free cycle.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <vector>

#include "alloc_guard.h"
#include "echo_nodes.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/can_robot_io.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;
namespace fw = stride::firmware;

namespace {

struct Rig {
  BusMap map = default_bus_map();
  fw::FirmwareConfig cfg = fw::master_config_for(map, 150.0, 5.0, 3);
  std::vector<std::unique_ptr<InProcessHub>> hubs;
  std::vector<std::unique_ptr<InProcessBus>> m, n;
  std::vector<std::unique_ptr<test::EchoNodes>> nodes;
  std::vector<CanBus*> ptrs;
  fw::CanRobotIo io;
  fw::Measurements meas;
  fw::ActuatorCommands cmd;
  std::vector<bool> mute;  // per bus: the nodes stop answering
  std::int64_t t_ns = 0;

  Rig() {
    for (int b = 0; b < map.num_buses; ++b) {
      hubs.push_back(std::make_unique<InProcessHub>("b" + std::to_string(b)));
      m.push_back(hubs.back()->attach("master"));
      n.push_back(hubs.back()->attach("nodes"));
      ptrs.push_back(m.back().get());
      nodes.push_back(std::make_unique<test::EchoNodes>(map, b, *n.back()));
      nodes.back()->boot();
      mute.push_back(false);
    }
    EXPECT_EQ(io.configure(cfg, ptrs), stride::core::Status::kOk);
  }
  void poll() {
    for (int b = 0; b < map.num_buses; ++b)
      if (!mute[static_cast<std::size_t>(b)]) nodes[static_cast<std::size_t>(b)]->poll();
  }
  void cycle() {
    io.read(t_ns, meas);
    io.write(t_ns, cmd);
    poll();
    t_ns += cfg.period_ns;
  }
  void start() {
    ASSERT_EQ(io.activate(), stride::core::Status::kOk);
    poll();  // configs + NMT start
  }
  template <typename F>
  void each_drive(F f) {
    for (auto& bus : nodes)
      for (auto& j : bus->joints) f(j);
  }
};

TEST(CanMaster, ActivateConfiguresEveryDriveAndStartsEveryNode) {
  Rig r;
  r.start();
  r.each_drive([](const test::EchoNodes::Joint& j) {
    EXPECT_TRUE(j.drive.configured()) << int(j.node);
    EXPECT_DOUBLE_EQ(j.drive.config().tau_max_Nm, 150.0);
    EXPECT_DOUBLE_EQ(j.drive.config().kd_safe_Nmspr, 5.0);
    EXPECT_EQ(j.drive.config().cmd_timeout_syncs, 3);
  });
  for (auto& b : r.nodes) EXPECT_EQ(b->nmt, NmtState::kOperational);
}

TEST(CanMaster, TorqueEnableHandshake) {
  Rig r;
  r.start();
  r.cmd.torque_enable = true;
  r.cmd.tau_Nm.fill(4.0);
  r.cycle();  // drives see kEnableRequest: kEnabled
  r.each_drive([](const test::EchoNodes::Joint& j) { EXPECT_EQ(j.drive.state(), DriveState::kEnabled); });
  r.cycle();  // the master read kEnabled: kTorque
  r.each_drive([](const test::EchoNodes::Joint& j) {
    EXPECT_EQ(j.drive.state(), DriveState::kTorque);
    EXPECT_DOUBLE_EQ(j.tau_Nm, 4.0);
  });
  r.cycle();
  for (int k = 0; k < 15; ++k) EXPECT_TRUE(r.meas.nodes[static_cast<std::size_t>(k)].seen) << k;
  for (double tau : r.meas.tau_Nm) EXPECT_NEAR(tau, 4.0, 0.01);  // the drives echo the torque in force
}

TEST(CanMaster, DampingThenDisable) {
  Rig r;
  r.start();
  r.cmd.torque_enable = true;
  for (int i = 0; i < 3; ++i) r.cycle();
  r.cmd.torque_enable = false;
  r.cmd.damping = true;
  r.cycle();
  r.each_drive([](const test::EchoNodes::Joint& j) { EXPECT_EQ(j.drive.state(), DriveState::kDamping); });
  r.cmd.damping = false;
  r.cycle();
  r.each_drive([](const test::EchoNodes::Joint& j) { EXPECT_EQ(j.drive.state(), DriveState::kDisabled); });
}

TEST(CanMaster, EstopLatchesEveryDriveAndReportsIt) {
  Rig r;
  r.start();
  r.cmd.torque_enable = true;
  for (int i = 0; i < 3; ++i) r.cycle();
  r.cmd.estop = true;
  r.cycle();
  r.cmd.estop = false;
  r.cycle();
  r.each_drive([](const test::EchoNodes::Joint& j) { EXPECT_EQ(j.drive.state(), DriveState::kEstop); });
  r.cycle();
  EXPECT_TRUE(r.meas.hw_estop);  // the drives report kEstop
  for (int k = 0; k < 12; ++k)
    EXPECT_TRUE(r.meas.nodes[static_cast<std::size_t>(k)].emcy) << k;  // EMCY kEstopReceived
}

TEST(CanMaster, SilentBusIsHeldNotRefreshed) {
  Rig r;
  r.start();
  r.cmd.torque_enable = true;
  for (int i = 0; i < 4; ++i) r.cycle();
  r.mute[3] = true;  // can3: the foot roll drives and both foot sensors
  for (int i = 0; i < 5; ++i) r.cycle();
  for (std::size_t k = 0; k < r.cfg.nodes.size(); ++k) {
    const bool on_muted = r.cfg.nodes[k].bus == 3;
    EXPECT_EQ(r.meas.nodes[k].held_cycles > 0, on_muted) << k;
  }
}

TEST(CanMaster, CycleIsAllocationFree) {
  Rig r;
  r.start();
  r.cmd.torque_enable = true;
  for (int i = 0; i < 3; ++i) r.cycle();
  stride::test::AllocGuard g;
  for (int i = 0; i < 1000; ++i) {
    r.io.read(r.t_ns, r.meas);  // master side only (the echo nodes are test code that allocates)
    r.io.write(r.t_ns, r.cmd);
  }
  EXPECT_EQ(g.allocations(), 0u);
}

}  // namespace
