// stride-can-lockstep: a test master (the firmware's CAN master, CanRobotIo, driven by
// a scripted torque) and the emulated nodes (EchoNodes, one process per bus) as
// separate processes, in lockstep: the master sends commands + SYNC, waits until every
// node answered that SYNC, logs the answers, and only then starts the next cycle. The log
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
#include "stride/drivers/bus_map.h"
#include "stride/drivers/socketcan_bus.h"
#include "stride/drivers/virtual_bus.h"
#include "stride/firmware/can_robot_io.h"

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
  world.reset_standing();
  stride::simhost::NodeEmulator nodes(
      world, map, std::span<CanBus* const>(ptrs.data(), static_cast<std::size_t>(map.num_buses)));
  nodes.boot();
  // Lockstep: once SYNC k is held on every bus, release that cycle on all buses,
  // handle it (fixed bus order), then advance the world one period.
  while (g_stop == 0) {
    bool any = false;
    for (auto& bus : buses) any = bus->wait_readable(any ? 0 : 2000000) || any;
    bool all = true;
    for (auto& g : gates) {
      g->pump();
      all = g->holds_sync() && all;
    }
    if (!all) continue;
    for (auto& g : gates) g->release_cycle();
    nodes.poll();
    nodes.advance_period();
  }
  return nodes.codec().rejected() == 0 ? 0 : 1;
}
#endif

// A CanBus decorator that keeps a copy of every frame read (the log's source).
class TapBus final : public CanBus {
 public:
  explicit TapBus(CanBus& inner) : inner_(&inner) {}
  IoResult read(std::span<CanFrame> out) noexcept override {
    const IoResult r = inner_->read(out);
    for (std::uint32_t i = 0; i < r.count; ++i) seen.push_back(out[i]);
    return r;
  }
  IoResult write(std::span<const CanFrame> f) noexcept override { return inner_->write(f); }
  BusStatus status() const noexcept override { return inner_->status(); }
  BusCounters counters() const noexcept override { return inner_->counters(); }
  Status set_filters(std::span<const CanFilter> f) noexcept override { return inner_->set_filters(f); }
  void set_restart_policy(const RestartPolicy& p) noexcept override { inner_->set_restart_policy(p); }
  void poll_restart() noexcept override { inner_->poll_restart(); }
  Status restart() noexcept override { return inner_->restart(); }
  bool wait_readable(std::int64_t t) noexcept override { return inner_->wait_readable(t); }
  const char* name() const noexcept override { return inner_->name(); }
  std::vector<CanFrame> seen;

 private:
  CanBus* inner_;
};

int run_master(const Args& a, const char* self) {
  namespace proto = stride::drivers::proto;
  const BusMap map = default_bus_map();
  std::vector<std::unique_ptr<CanBus>> buses;
  std::vector<std::unique_ptr<TapBus>> taps;
  for (int b = 0; b < map.num_buses; ++b) {
    buses.push_back(open_bus(a, b, true, "master"));
    if (!buses.back()) return 2;
    taps.push_back(std::make_unique<TapBus>(*buses.back()));
  }
  std::vector<pid_t> kids;
  const int nkids = a.nodes == "sim" ? 1 : map.num_buses;
  for (int b = 0; b < nkids; ++b) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string bs = std::to_string(b);
      if (a.nodes == "sim")
        execl(self, self, "sim", "--kind", a.kind.c_str(), "--prefix", a.prefix.c_str(),
              static_cast<char*>(nullptr));
      else
        execl(self, self, "nodes", "--kind", a.kind.c_str(), "--bus", bs.c_str(), "--prefix",
              a.prefix.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    kids.push_back(pid);
  }
  std::array<CanBus*, kMaxBuses> ptrs{};
  for (int b = 0; b < map.num_buses; ++b)
    ptrs[static_cast<std::size_t>(b)] = taps[static_cast<std::size_t>(b)].get();
  const stride::firmware::FirmwareConfig cfg = stride::firmware::master_config_for(map, 200.0, 20.0, 2);
  stride::firmware::CanRobotIo io;
  if (io.configure(cfg, std::span<CanBus* const>(ptrs.data(), static_cast<std::size_t>(map.num_buses))) !=
      stride::core::Status::kOk)
    return 2;
  stride::firmware::Measurements m;
  const auto take = [&taps]() {
    std::vector<CanFrame> v;
    for (auto& t : taps) {
      v.insert(v.end(), t->seen.begin(), t->seen.end());
      t->seen.clear();
    }
    return v;
  };

  // Wait for every node's boot-up heartbeat (the node processes are up).
  int booted = 0;
  for (int tries = 0; tries < 400 && booted < proto::kNumNodes; ++tries) {
    for (auto& bus : buses) bus->wait_readable(5000000);
    io.read(0, m);
    booted = 0;
    for (int i = 0; i < proto::kNumNodes; ++i)
      booted += m.nodes[static_cast<std::size_t>(i)].heartbeat_seen ? 1 : 0;
  }
  (void)take();
  std::FILE* log = std::fopen(a.log.c_str(), "w");
  if (log == nullptr) return 2;
  int rc = 0;
  if (booted < proto::kNumNodes) {
    std::fprintf(stderr, "stride-can-lockstep: only %d of %d nodes booted\n", booted, proto::kNumNodes);
    rc = 1;
  }
  if (rc == 0 && io.activate() != stride::core::Status::kOk) rc = 2;  // JOINT_CONFIG + NMT start
  bool reached_active = false;
  std::vector<CanFrame> heartbeats;  // time-triggered: logged as a sorted set at the end
  std::array<proto::DriveState, proto::kNumJoints> drive{};
  stride::firmware::ActuatorCommands cmd;
  cmd.torque_enable = true;
  const int estop_at = a.cycles - 20;
  for (int c = 0; c < a.cycles && rc == 0; ++c) {
    for (int j = 0; j < proto::kNumJoints; ++j)
      cmd.tau_Nm[static_cast<std::size_t>(j)] = 20.0 * std::sin(0.05 * c + j);
    cmd.estop = c == estop_at;
    io.write(c, cmd);
    // Lockstep: wait for all answers to this SYNC (the e-stop cycle's answers come late:
    // the drives latch it at once, then answer the SYNC).
    (void)io.wait_step(500'000'000);
    io.read(c, m);
    std::vector<CanFrame> got;
    for (const CanFrame& f : take()) {
      proto::Message msg;
      if (proto::classify(f.id).kind == proto::MsgKind::kHeartbeat) {
        heartbeats.push_back(f);
        continue;
      }
      if (proto::decode(f, msg) == proto::DecodeError::kOk && msg.id.kind == proto::MsgKind::kJointState)
        drive[static_cast<std::size_t>(proto::joint_of_node(msg.id.node))] = msg.joint_state.state;
      got.push_back(f);
    }
    const int torque = static_cast<int>(std::count(drive.begin(), drive.end(), proto::DriveState::kTorque));
    if (torque == proto::kNumJoints) reached_active = true;
    std::sort(got.begin(), got.end(), [](const CanFrame& x, const CanFrame& y) {
      return x.id != y.id ? x.id < y.id : std::memcmp(x.data.data(), y.data.data(), 8) < 0;
    });
    std::fprintf(log, "cycle %d torque %d sync %u:", c, torque, io.sync_counter());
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
    io.read(a.cycles, m);
    const std::vector<CanFrame> late = take();
    for (const CanFrame& f : late)
      if (proto::classify(f.id).kind == proto::MsgKind::kHeartbeat) heartbeats.push_back(f);
    quiet = late.empty() ? quiet + 1 : 0;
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
  const bool all_estop = std::all_of(drive.begin(), drive.end(),
                                     [](proto::DriveState s) { return s == proto::DriveState::kEstop; });
  const unsigned long long rejected = io.codec_counters().rejected();
  std::fprintf(log, "result reached_active %d all_estop %d rejected %llu\n", reached_active ? 1 : 0,
               all_estop ? 1 : 0, rejected);
  std::fclose(log);
  if (a.kind == "vbus")
    for (int b = 0; b < map.num_buses; ++b) VirtualBus::unlink(bus_name(a, b));
  if (rc != 0) return rc;
  if (!reached_active || !all_estop || rejected != 0 || kids_failed != 0) {
    std::fprintf(
        stderr,
        "stride-can-lockstep: scenario failed (active %d, estop %d, rejected %llu, nodes failed %d)\n",
        reached_active, all_estop, rejected, kids_failed);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s run|nodes --kind vbus|socketcan [--cycles N] [--log FILE] [--bus B]\n",
                 argv[0]);
    return 2;
  }
  a.mode = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--kind")
      a.kind = v;
    else if (k == "--log")
      a.log = v;
    else if (k == "--cycles")
      a.cycles = std::stoi(v);
    else if (k == "--bus")
      a.bus = std::stoi(v);
    else if (k == "--prefix")
      a.prefix = v;
    else if (k == "--nodes")
      a.nodes = v;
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
