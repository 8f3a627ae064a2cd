// Benchmarks of drivers/: codec ns per frame; per-cycle cost of reading and
// writing every node on each bus implementation.
//   BM_Codec*        encode / decode of one frame
//   BM_BusCycle/*    pure bus cost of one 400 Hz cycle on the default 4-bus map:
//                    the master writes 12 commands + 4 SYNC, the node side writes
//                    the 27 cyclic answers, both sides read everything
//   BM_MasterCycle/* one full cycle of the protocol's master (firmware::CanRobotIo:
//                    decode, calibration, plausibility, freshness, encode) against the
//                    echo nodes (node side included)
// SocketCAN variants need AF_CAN: run this binary inside user-mode Linux
// (tools/uml/stride-uml-run -- bench_drivers); elsewhere they are skipped
// with a message. UML's syscalls are slower than a native kernel's.
#include <benchmark/benchmark.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>
#include "echo_nodes.h"
#include "stride/drivers/bus_map.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/drivers/protocol.h"
#include "stride/drivers/socketcan_bus.h"
#include "stride/drivers/virtual_bus.h"
#include "stride/firmware/can_robot_io.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;

static void BM_CodecEncodeJointCommand(benchmark::State& st) {
  JointCommand c;
  c.control = JointControl::kTorque;
  CanFrame f;
  double tau = 0.0;
  for (auto _ : st) {
    c.tau_Nm = tau;
    tau = tau > 100.0 ? -100.0 : tau + 0.37;
    benchmark::DoNotOptimize(encode(4, c, f));
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_CodecEncodeJointCommand);

static void BM_CodecDecodeJointState(benchmark::State& st) {
  JointState s;
  s.q_rad = 0.3;
  s.tau_Nm = 12.0;
  s.sync_counter = 5;
  CanFrame f;
  (void)encode(3, s, f);
  std::uint8_t node = 0;
  JointState out;
  for (auto _ : st) {
    benchmark::DoNotOptimize(decode(f, node, out));
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_CodecDecodeJointState);

/// The 27 cyclic answer frames of one cycle (all nodes) plus 12 commands and SYNC.
static std::vector<CanFrame> cycle_frames() {
  std::vector<CanFrame> v;
  CanFrame f;
  for (int j = 0; j < kNumJoints; ++j) {
    JointState s;
    s.q_rad = 0.01 * j;
    s.sync_counter = 7;
    (void)encode(joint_node(j), s, f);
    v.push_back(f);
    JointCommand c;
    c.tau_Nm = j;
    c.sync_counter = 7;
    (void)encode(joint_node(j), c, f);
    v.push_back(f);
  }
  (void)encode(ImuGyro{}, f);
  v.push_back(f);
  (void)encode(ImuAccel{}, f);
  v.push_back(f);
  (void)encode(ImuQuat{}, f);
  v.push_back(f);
  for (int s = 0; s < 2; ++s) {
    (void)encode(foot_node(s), FootForce{}, f);
    v.push_back(f);
    (void)encode(foot_node(s), FootMoment{}, f);
    v.push_back(f);
  }
  (void)encode(Sync{7}, f);
  v.push_back(f);
  return v;
}

static void BM_CodecDecodeMixed(benchmark::State& st) {
  const auto frames = cycle_frames();
  Message m;
  CodecCounters cc;
  for (auto _ : st) {
    for (const CanFrame& f : frames) benchmark::DoNotOptimize(decode(f, m, &cc));
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(frames.size()));
  st.SetLabel("items = frames; ns/frame = time / frames");
}
BENCHMARK(BM_CodecDecodeMixed);

// ---- buses -------------------------------------------------------------------

enum Kind { kInProcess = 0, kVirtualLogical = 1, kVirtualRealTime = 2, kSocketCan = 3 };

struct Buses {
  std::vector<std::unique_ptr<InProcessHub>> hubs;
  std::vector<std::unique_ptr<CanBus>> master, nodes;
  std::vector<std::string> vnames;
  ~Buses() {
    master.clear();
    nodes.clear();
    for (const auto& n : vnames) VirtualBus::unlink(n);
  }
};

static bool open_buses(Kind k, int n, Buses& b, std::string& why) {
  for (int i = 0; i < n; ++i) {
    if (k == kInProcess) {
      b.hubs.push_back(std::make_unique<InProcessHub>("bench" + std::to_string(i)));
      b.master.push_back(b.hubs.back()->attach("master"));
      b.nodes.push_back(b.hubs.back()->attach("nodes"));
    } else if (k == kSocketCan) {
      if (!SocketCanBus::available(&why)) return false;
      b.master.push_back(SocketCanBus::open("vcan" + std::to_string(i), {}, &why));
      b.nodes.push_back(SocketCanBus::open("vcan" + std::to_string(i), {}, &why));
      if (!b.master.back() || !b.nodes.back()) return false;
    } else {
      VirtualBusConfig c;
      c.timing =
          k == kVirtualLogical ? VirtualBusConfig::Timing::kLogical : VirtualBusConfig::Timing::kRealTime;
      const std::string name = "bench" + std::to_string(getpid()) + "-" + std::to_string(i);
      b.vnames.push_back(name);
      b.master.push_back(VirtualBus::create(name, c, "master", &why));
      b.nodes.push_back(VirtualBus::attach(name, "nodes", &why));
      if (!b.master.back() || !b.nodes.back()) return false;
    }
  }
  return true;
}

static const char* kind_name(Kind k) {
  switch (k) {
    case kInProcess:
      return "inprocess";
    case kVirtualLogical:
      return "vbus-logical";
    case kVirtualRealTime:
      return "vbus-realtime";
    case kSocketCan:
      return "socketcan";
  }
  return "?";
}

static void BM_BusCycle(benchmark::State& st) {
  const Kind k = static_cast<Kind>(st.range(0));
  const BusMap map = default_bus_map();
  Buses b;
  std::string why;
  if (!open_buses(k, map.num_buses, b, why)) {
    st.SkipWithError(("cannot open buses: " + why).c_str());
    return;
  }
  // Split the cycle's frames per bus: master side (commands + SYNC), node side (answers).
  std::array<std::vector<CanFrame>, kMaxBuses> mtx, ntx;
  for (const CanFrame& f : cycle_frames()) {
    const MsgId id = classify(f.id);
    if (id.kind == MsgKind::kSync) {
      for (int i = 0; i < map.num_buses; ++i) mtx[static_cast<std::size_t>(i)].push_back(f);
    } else if (id.kind == MsgKind::kJointCommand) {
      mtx[static_cast<std::size_t>(map.bus_of(id.node))].push_back(f);
    } else {
      ntx[static_cast<std::size_t>(map.bus_of(id.node))].push_back(f);
    }
  }
  std::array<CanFrame, 64> rx;
  std::int64_t frames = 0;
  for (auto _ : st) {
    for (int i = 0; i < map.num_buses; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      (void)b.master[ui]->write(mtx[ui]);
      (void)b.nodes[ui]->write(ntx[ui]);
      frames += b.nodes[ui]->read(rx).count;
      frames += b.master[ui]->read(rx).count;
    }
  }
  st.counters["frames_per_cycle"] =
      benchmark::Counter(static_cast<double>(frames) / static_cast<double>(st.iterations()));
  st.SetLabel(kind_name(k));
}
BENCHMARK(BM_BusCycle)->Arg(kInProcess)->Arg(kVirtualLogical)->Arg(kSocketCan);

static void BM_MasterCycle(benchmark::State& st) {
  const Kind k = static_cast<Kind>(st.range(0));
  const BusMap map = default_bus_map();
  Buses b;
  std::string why;
  if (!open_buses(k, map.num_buses, b, why)) {
    st.SkipWithError(("cannot open buses: " + why).c_str());
    return;
  }
  std::vector<CanBus*> ptrs;
  std::vector<std::unique_ptr<stride::drivers::test::EchoNodes>> nodes;
  for (int i = 0; i < map.num_buses; ++i) {
    ptrs.push_back(b.master[static_cast<std::size_t>(i)].get());
    nodes.push_back(
        std::make_unique<stride::drivers::test::EchoNodes>(map, i, *b.nodes[static_cast<std::size_t>(i)]));
  }
  const stride::firmware::FirmwareConfig cfg = stride::firmware::master_config_for(map, 200.0, 20.0, 3);
  stride::firmware::CanRobotIo io;
  if (io.configure(cfg, ptrs) != stride::core::Status::kOk || io.activate() != stride::core::Status::kOk) {
    st.SkipWithError("master configuration failed");
    return;
  }
  stride::firmware::Measurements m;
  stride::firmware::ActuatorCommands cmd;
  cmd.torque_enable = true;
  auto cycle = [&] {
    io.write(0, cmd);
    for (auto& n : nodes) n->poll();
    io.read(0, m);
  };
  for (auto& n : nodes) n->poll();  // configs + NMT start
  for (int i = 0; i < 10; ++i) cycle();
  bool torque = true;
  for (auto& n : nodes)
    for (auto& j : n->joints) torque = torque && j.drive.state() == DriveState::kTorque;
  if (!torque) {
    st.SkipWithError("the drives did not reach kTorque");
    return;
  }
  for (auto _ : st) cycle();
  st.counters["frames"] = m.rx_frames;
  st.SetLabel(kind_name(k));
}
BENCHMARK(BM_MasterCycle)->Arg(kInProcess)->Arg(kVirtualLogical)->Arg(kSocketCan);
