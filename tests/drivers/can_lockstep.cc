// stride-can-lockstep: a driver-level test master (MasterNodeSet) and the
// emulated nodes (EchoNodes, one process per bus) as separate processes, in
// lockstep: the master sends commands + SYNC, waits until every node answered
// that SYNC, logs the answers, and only then starts the next cycle. The log
// holds the raw bytes of every received frame per cycle, sorted by COB-ID, and
// no timestamps, so the same scenario over vcan (SocketCAN inside UML) and over
// the user-space VirtualBus must give bitwise identical logs.
//
//   stride-can-lockstep run   --kind vbus|socketcan [--cycles N] --log FILE [--prefix P]
//   stride-can-lockstep nodes --kind vbus|socketcan --bus B [--prefix P]   (started by run, --nodes echo)
//   stride-can-lockstep sim   --kind vbus|socketcan [--prefix P]           (started by run, --nodes sim)
// --nodes echo: one process per bus with the minimal echo nodes (tests/drivers/support);
// --nodes sim:  one simulator process with simhost's NodeEmulator on a Simbody World
//               (built when simhost is), the default when available. The simulator
//               advances the world one period once SYNC k has arrived on every bus, so
//               the sampling instants do not depend on arrival order. Heartbeats are
//               time-triggered (simulated time): they are logged as a sorted set at the
//               end, not per cycle.
// Exit status: 0 scenario passed; 1 scenario failed; 2 usage / bus error.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "echo_nodes.h"
#ifdef STRIDE_LOCKSTEP_SIMHOST
#include "stride/simhost/lockstep_gate.h"
#include "stride/simhost/nodes.h"
#include "stride/simhost/world.h"
#endif
#include "stride/drivers/node_set.h"
#include "stride/drivers/socketcan_bus.h"
#include "stride/drivers/virtual_bus.h"

using namespace stride::drivers;

namespace {

struct Args {
  std::string mode, kind = "vbus", log, prefix = "lockstep";
#ifdef STRIDE_LOCKSTEP_SIMHOST
  std::string nodes = "sim";
#else
  std::string nodes = "echo";
#endif
  int cycles = 160;
  int bus = -1;
};

std::string bus_name(const Args& a, int b) {
  if (a.kind == "socketcan") return "vcan" + std::to_string(b);
  return a.prefix + "-can" + std::to_string(b);
}

std::unique_ptr<CanBus> open_bus(const Args& a, int b, bool create, const std::string& endpoint) {
  std::string err;
  std::unique_ptr<CanBus> bus;
  if (a.kind == "socketcan") {
    SocketCanOptions o;
    o.fd = false;
    bus = SocketCanBus::open(bus_name(a, b), o, &err);
  } else if (create) {
    VirtualBusConfig c;
    c.timing = VirtualBusConfig::Timing::kRealTime;
    bus = VirtualBus::create(bus_name(a, b), c, endpoint, &err);
  } else {
    bus = VirtualBus::attach(bus_name(a, b), endpoint, &err);
  }
  if (!bus) std::fprintf(stderr, "stride-can-lockstep: cannot open bus %d: %s\n", b, err.c_str());
  return bus;
}

volatile sig_atomic_t g_stop = 0;
void on_term(int) { g_stop = 1; }

int run_nodes(const Args& a) {
  auto bus = open_bus(a, a.bus, false, "nodes" + std::to_string(a.bus));
  if (!bus) return 2;
  signal(SIGTERM, on_term);
  const BusMap map = default_bus_map();
  test::EchoNodes nodes(map, a.bus, *bus);
  nodes.boot();
  while (g_stop == 0) {
    bus->wait_readable(50000000);
    nodes.poll();
  }
  return nodes.codec.rejected() == 0 ? 0 : 1;
}

#ifdef STRIDE_LOCKSTEP_SIMHOST
// The simulator's lockstep gate (simhost/lockstep_gate.h, what stride-sim uses): holds the
// frames of each bus back until SYNC k is held on every bus, then releases that cycle on
// all buses at once, so NodeEmulator::poll() handles them in a fixed bus order.
using stride::simhost::GateBus;

int run_sim(const Args& a) {
  const BusMap map = default_bus_map();
  std::vector<std::unique_ptr<CanBus>> buses;
  std::vector<std::unique_ptr<GateBus>> gates;
  std::array<CanBus*, kMaxBuses> ptrs{};
  for (int b = 0; b < map.num_buses; ++b) {
    buses.push_back(open_bus(a, b, false, "sim"));
    if (!buses.back()) return 2;
    gates.push_back(std::make_unique<GateBus>(*buses.back()));
    ptrs[static_cast<std::size_t>(b)] = gates.back().get();
  }
  signal(SIGTERM, on_term);
  stride::simhost::World world;
  world.resetStanding();
  stride::simhost::NodeEmulator nodes(world, map, std::span<CanBus* const>(ptrs.data(), static_cast<std::size_t>(map.num_buses)));
  nodes.boot();
  // Lockstep: once SYNC k is held on every bus, release that cycle on all buses,
  // handle it (fixed bus order), then advance the world one period.
  while (g_stop == 0) {
    bool any = false;
    for (auto& bus : buses) any = bus->wait_readable(any ? 0 : 2000000) || any;
    bool all = true;
    for (auto& g : gates) {
      g->pump();
      all = g->holdsSync() && all;
    }
    if (!all) continue;
    for (auto& g : gates) g->releaseCycle();
    nodes.poll();
    nodes.advancePeriod();
  }
  return nodes.codec().rejected() == 0 ? 0 : 1;
}
#endif

int run_master(const Args& a, const char* self) {
  const BusMap map = default_bus_map();
  std::vector<std::unique_ptr<CanBus>> buses;
  for (int b = 0; b < map.num_buses; ++b) {
    buses.push_back(open_bus(a, b, true, "master"));
    if (!buses.back()) return 2;
  }
  std::vector<pid_t> kids;
  const int nkids = a.nodes == "sim" ? 1 : map.num_buses;
  for (int b = 0; b < nkids; ++b) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string bs = std::to_string(b);
      if (a.nodes == "sim")
        execl(self, self, "sim", "--kind", a.kind.c_str(), "--prefix", a.prefix.c_str(), static_cast<char*>(nullptr));
      else
        execl(self, self, "nodes", "--kind", a.kind.c_str(), "--bus", bs.c_str(), "--prefix", a.prefix.c_str(),
              static_cast<char*>(nullptr));
      _exit(127);
    }
    kids.push_back(pid);
  }
  std::array<CanBus*, kMaxBuses> ptrs{};
  for (int b = 0; b < map.num_buses; ++b) ptrs[static_cast<std::size_t>(b)] = buses[static_cast<std::size_t>(b)].get();
  NodeSetOptions opt;
  opt.joint_config.tau_max_Nm = 200.0;
  opt.joint_config.kd_safe_Nmspr = 20.0;
  opt.joint_config.cmd_timeout_syncs = 2;
  MasterNodeSet set(map, std::span<CanBus* const>(ptrs.data(), static_cast<std::size_t>(map.num_buses)), opt);

  // Wait for every node's boot-up heartbeat (the node processes are up).
  int booted = 0;
  for (int tries = 0; tries < 400 && booted < stride::drivers::proto::kNumNodes; ++tries) {
    for (auto& bus : buses) bus->wait_readable(5000000);
    set.read(0);
    booted = 0;
    for (int i = 0; i < stride::drivers::proto::kNumNodes; ++i) booted += set.health(i).rx_ok > 0 ? 1 : 0;
  }
  std::FILE* log = std::fopen(a.log.c_str(), "w");
  if (log == nullptr) return 2;
  int rc = 0;
  if (booted < stride::drivers::proto::kNumNodes) {
    std::fprintf(stderr, "stride-can-lockstep: only %d of %d nodes booted\n", booted, stride::drivers::proto::kNumNodes);
    rc = 1;
  }
  bool reached_active = false;
  std::vector<CanFrame> heartbeats;  // time-triggered: logged as a sorted set at the end
  std::array<double, stride::drivers::proto::kNumJoints> tau{};
  set.configure();
  const int estop_at = a.cycles - 20;
  for (int c = 0; c < a.cycles && rc == 0; ++c) {
    if (set.phase() == SetPhase::kInactive && !reached_active) set.activate();
    if (c == estop_at) set.estop(stride::drivers::proto::kEstopTest);
    for (int j = 0; j < stride::drivers::proto::kNumJoints; ++j)
      tau[static_cast<std::size_t>(j)] = 20.0 * std::sin(0.05 * c + j);
    set.write(tau, true);
    // Lockstep: wait for all answers to this SYNC (cyclic phases), or for
    // quiet (configure / e-stop phases, where not every node answers).
    std::vector<CanFrame> got;
    int quiet = 0;
    while (quiet < 4) {
      bool any = false;
      for (auto& bus : buses) any = bus->wait_readable(any ? 0 : 5000000) || any;
      set.read(c);
      for (const CanFrame& f : set.last_rx()) {
        if (stride::drivers::proto::classify(f.id).kind == stride::drivers::proto::MsgKind::kHeartbeat)
          heartbeats.push_back(f);
        else
          got.push_back(f);
      }
      if (set.cycle_complete()) break;
      quiet = set.last_rx().empty() ? quiet + 1 : 0;
    }
    if (set.phase() == SetPhase::kActive) reached_active = true;
    std::sort(got.begin(), got.end(), [](const CanFrame& x, const CanFrame& y) {
      return x.id != y.id ? x.id < y.id : std::memcmp(x.data.data(), y.data.data(), 8) < 0;
    });
    std::fprintf(log, "cycle %d phase %s sync %u:", c, to_string(set.phase()), set.sample().sync_counter);
    for (const CanFrame& f : got) {
      std::fprintf(log, " %03X#", f.id);
      for (int i = 0; i < f.len; ++i) std::fprintf(log, "%02X", f.data[static_cast<std::size_t>(i)]);
    }
    std::fprintf(log, "\n");
  }
  // Collect the heartbeats still in flight (the simulator sends them between SYNCs).
  for (int quiet = 0; quiet < 10;) {
    bool any = false;
    for (auto& bus : buses) any = bus->wait_readable(any ? 0 : 20000000) || any;
    set.read(a.cycles);
    for (const CanFrame& f : set.last_rx())
      if (stride::drivers::proto::classify(f.id).kind == stride::drivers::proto::MsgKind::kHeartbeat)
        heartbeats.push_back(f);
    quiet = set.last_rx().empty() ? quiet + 1 : 0;
  }
  std::sort(heartbeats.begin(), heartbeats.end(), [](const CanFrame& x, const CanFrame& y) {
    return x.id != y.id ? x.id < y.id : x.data[0] < y.data[0];
  });
  std::fprintf(log, "heartbeats %zu:", heartbeats.size());
  for (const CanFrame& f : heartbeats) std::fprintf(log, " %03X#%02X", f.id, f.data[0]);
  std::fprintf(log, "\n");
  for (pid_t k : kids) kill(k, SIGTERM);
  int kids_failed = 0;
  for (pid_t k : kids) {
    int st = 0;
    waitpid(k, &st, 0);
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) ++kids_failed;
  }
  const auto& js = set.sample().joints;
  const bool all_estop = std::all_of(js.begin(), js.end(), [](const auto& s) {
    return s.state == stride::drivers::proto::DriveState::kEstop;
  });
  std::fprintf(log, "result reached_active %d final_phase %s all_estop %d rejected %llu\n", reached_active ? 1 : 0,
               to_string(set.phase()), all_estop ? 1 : 0,
               static_cast<unsigned long long>(set.codec_counters().rejected()));
  std::fclose(log);
  if (a.kind == "vbus")
    for (int b = 0; b < map.num_buses; ++b) VirtualBus::unlink(bus_name(a, b));
  if (rc != 0) return rc;
  if (!reached_active || !all_estop || set.codec_counters().rejected() != 0 || kids_failed != 0) {
    std::fprintf(stderr, "stride-can-lockstep: scenario failed (active %d, estop %d, rejected %llu, nodes failed %d)\n",
                 reached_active, all_estop, static_cast<unsigned long long>(set.codec_counters().rejected()),
                 kids_failed);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s run|nodes --kind vbus|socketcan [--cycles N] [--log FILE] [--bus B]\n", argv[0]);
    return 2;
  }
  a.mode = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--kind") a.kind = v;
    else if (k == "--log") a.log = v;
    else if (k == "--cycles") a.cycles = std::stoi(v);
    else if (k == "--bus") a.bus = std::stoi(v);
    else if (k == "--prefix") a.prefix = v;
    else if (k == "--nodes") a.nodes = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (a.kind != "vbus" && a.kind != "socketcan") return 2;
  if (a.mode == "nodes") return run_nodes(a);
#ifdef STRIDE_LOCKSTEP_SIMHOST
  if (a.mode == "sim") return run_sim(a);
#endif
  if (a.nodes != "echo" && a.nodes != "sim") return 2;
  if (a.mode == "run" && !a.log.empty()) {
    // Virtual-bus segment names are per run, so that parallel runs never share a bus.
    if (a.kind == "vbus") a.prefix += "-" + std::to_string(getpid());
    return run_master(a, "/proc/self/exe");
  }
  return 2;
}
