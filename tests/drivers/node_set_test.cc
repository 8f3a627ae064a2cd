// MasterNodeSet lifecycle, freshness and faults against the echo nodes over the
// in-process bus (deterministic, single thread).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <memory>
#include <vector>

#include "alloc_guard.h"
#include "echo_nodes.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/drivers/node_set.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;

namespace {
struct Rig {
  BusMap map = default_bus_map();
  std::vector<std::unique_ptr<InProcessHub>> hubs;
  std::vector<std::unique_ptr<InProcessBus>> m, n;
  std::vector<std::unique_ptr<test::EchoNodes>> nodes;
  std::array<CanBus*, kMaxBuses> ptrs{};
  std::unique_ptr<MasterNodeSet> set;
  std::array<double, kNumJoints> tau{};
  std::vector<bool> mute;  // per bus: the nodes stop answering

  Rig() {
    for (int b = 0; b < map.num_buses; ++b) {
      hubs.push_back(std::make_unique<InProcessHub>("b" + std::to_string(b)));
      m.push_back(hubs.back()->attach("master"));
      n.push_back(hubs.back()->attach("nodes"));
      ptrs[static_cast<std::size_t>(b)] = m.back().get();
      nodes.push_back(std::make_unique<test::EchoNodes>(map, b, *n.back()));
      mute.push_back(false);
    }
    NodeSetOptions opt;
    opt.joint_config.tau_max_Nm = 150.0;
    opt.joint_config.kd_safe_Nmspr = 5.0;
    set = std::make_unique<MasterNodeSet>(map, std::span<CanBus* const>(ptrs.data(), 4), opt);
  }
  void cycle(bool torque = true) {
    set->write(tau, torque);
    for (int b = 0; b < map.num_buses; ++b)
      if (!mute[static_cast<std::size_t>(b)]) nodes[static_cast<std::size_t>(b)]->poll();
    set->read(0);
  }
  void to_active() {
    set->configure();
    for (int i = 0; i < 20 && set->phase() != SetPhase::kActive; ++i) {
      if (set->phase() == SetPhase::kInactive) set->activate();
      cycle();
    }
  }
};
}  // namespace

TEST(NodeSet, LifecycleReachesActiveThroughTheHandshake) {
  Rig r;
  EXPECT_EQ(r.set->phase(), SetPhase::kUnconfigured);
  r.set->configure();
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kConfiguring);
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kInactive);  // all 12 config acks
  // No torque before the handshake: the drives are still disabled.
  for (const auto& js : r.set->sample().joints) EXPECT_NE(js.state, DriveState::kTorque);
  r.set->activate();
  std::vector<SetPhase> seen;
  for (int i = 0; i < 10; ++i) {
    r.cycle();
    seen.push_back(r.set->phase());
  }
  EXPECT_EQ(seen.front(), SetPhase::kStarting);
  EXPECT_NE(std::find(seen.begin(), seen.end(), SetPhase::kEnabling), seen.end());
  EXPECT_EQ(r.set->phase(), SetPhase::kActive);
  EXPECT_TRUE(r.set->all_fresh());
  r.tau.fill(10.0);
  r.cycle();
  r.cycle();
  for (const auto& js : r.set->sample().joints) {
    EXPECT_EQ(js.state, DriveState::kTorque);
    EXPECT_NEAR(js.tau_Nm, 10.0, 0.02);
  }
  EXPECT_EQ(r.set->codec_counters().rejected(), 0u);
}

TEST(NodeSet, SilentBusGoesStaleThenFault) {
  Rig r;
  r.to_active();
  ASSERT_EQ(r.set->phase(), SetPhase::kActive);
  r.mute[3] = true;  // feet and foot-roll drives stop answering
  r.cycle();
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kActive);  // 2 stale cycles: below the limit of 3
  EXPECT_FALSE(r.set->health(node_index(kFootLeftNode)).fresh);
  EXPECT_TRUE(r.set->health(node_index(joint_node(0))).fresh);
  r.cycle();
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kFault);
  EXPECT_GE(r.set->health(node_index(kFootLeftNode)).stale_cycles, 3u);
  // In fault the drives are commanded to damping.
  r.cycle();
  r.cycle();
  EXPECT_EQ(r.set->sample().joints[0].state, DriveState::kDamping);
}

TEST(NodeSet, NonFiniteTorqueBecomesSafeCommandAndFault) {
  Rig r;
  r.to_active();
  r.tau[5] = std::nan("");
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kFault);
  r.tau[5] = 0.0;
  r.cycle();
  EXPECT_EQ(r.set->sample().joints[5].state, DriveState::kDamping);
}

TEST(NodeSet, EstopLatchesEveryDrive) {
  Rig r;
  r.to_active();
  r.set->estop(kEstopOperator);
  r.cycle();
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kEstop);
  for (const auto& js : r.set->sample().joints) EXPECT_EQ(js.state, DriveState::kEstop);
  r.set->activate();  // ignored: e-stop is latched
  r.cycle();
  EXPECT_EQ(r.set->phase(), SetPhase::kEstop);
}

TEST(NodeSet, CycleIsAllocationFree) {
  Rig r;
  r.to_active();
  ASSERT_EQ(r.set->phase(), SetPhase::kActive);
  stride::test::AllocGuard g;
  for (int i = 0; i < 1000; ++i) {
    r.set->write(r.tau, true);
    r.set->read(0);  // master side only (the echo nodes are test code that allocates)
  }
  EXPECT_EQ(g.allocations(), 0u);
}

// ---- the node set over the user-space virtual bus with injected faults -------

#include <unistd.h>

#include "stride/drivers/virtual_bus.h"

namespace {
struct VRig {
  BusMap map = default_bus_map();
  std::vector<std::unique_ptr<VirtualBus>> m, n;
  std::vector<std::unique_ptr<test::EchoNodes>> nodes;
  std::array<CanBus*, kMaxBuses> ptrs{};
  std::unique_ptr<MasterNodeSet> set;
  std::array<double, kNumJoints> tau{};
  std::vector<std::string> names;
  explicit VRig(const FaultConfig& faults_bus0) {
    for (int b = 0; b < map.num_buses; ++b) {
      VirtualBusConfig c;
      c.timing = VirtualBusConfig::Timing::kLogical;
      if (b == 0) c.faults = faults_bus0;
      names.push_back("nodeset-" + std::to_string(getpid()) + "-" + std::to_string(b));
      m.push_back(VirtualBus::create(names.back(), c, "master"));
      n.push_back(VirtualBus::attach(names.back(), "nodes"));
      ptrs[static_cast<std::size_t>(b)] = m.back().get();
      nodes.push_back(std::make_unique<test::EchoNodes>(map, b, *n.back()));
    }
    NodeSetOptions opt;
    opt.joint_config.tau_max_Nm = 150.0;
    set = std::make_unique<MasterNodeSet>(map, std::span<CanBus* const>(ptrs.data(), 4), opt);
  }
  ~VRig() {
    for (const auto& s : names) VirtualBus::unlink(s);
  }
  void cycle() {
    set->write(tau, true);
    for (auto& nd : nodes) nd->poll();
    set->read(0);
  }
};
}  // namespace

TEST(NodeSetOverVirtualBus, LossIsSeenAsStaleFramesNotAsGarbage) {
  FaultConfig f;
  f.loss_rate = 0.02;
  f.seed = 99;
  VRig r(f);
  r.set->configure();
  for (int i = 0; i < 400; ++i) {
    if (r.set->phase() == SetPhase::kInactive) r.set->activate();
    r.cycle();
  }
  // Bus 0 (IMU, both hip yaws) lost frames: its nodes were stale sometimes; the
  // other buses never.
  const NodeHealth& imu = r.set->health(node_index(kImuNode));
  EXPECT_GT(imu.stale_cycles, 0u);
  EXPECT_EQ(r.set->health(node_index(joint_node(0))).stale_cycles, 0u);
  EXPECT_GT(r.m[0]->counters().lost + r.n[0]->counters().lost, 0u);
  EXPECT_EQ(r.set->codec_counters().rejected(), 0u);
}

TEST(NodeSetOverVirtualBus, MasterBusOffFaultsTheSetAndTheBusRestarts) {
  FaultConfig f;
  f.bus_off_at_frame = 400;
  f.bus_off_ns = 1000000;  // 1 ms of bus time
  std::strncpy(f.bus_off_endpoint.data(), "master", f.bus_off_endpoint.size() - 1);
  VRig r(f);
  RestartPolicy p;
  p.mode = RestartPolicy::Mode::kAuto;
  p.delay_ms = 2;
  p.max_restarts = 3;
  r.m[0]->set_restart_policy(p);
  r.set->configure();
  bool saw_bus_off = false;
  for (int i = 0; i < 200; ++i) {
    if (r.set->phase() == SetPhase::kInactive) r.set->activate();
    r.cycle();
    saw_bus_off = saw_bus_off || r.set->bus_off_mask() == 1u;
  }
  EXPECT_TRUE(saw_bus_off);
  EXPECT_EQ(r.set->phase(), SetPhase::kFault);
  EXPECT_EQ(r.m[0]->counters().bus_off_events, 1u);
  EXPECT_EQ(r.m[0]->counters().restarts, 1u);
  EXPECT_EQ(r.m[0]->status().state, BusState::kErrorActive);
}
