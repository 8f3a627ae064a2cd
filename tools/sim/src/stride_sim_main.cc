// stride-sim: the simulator process. Serves every emulated CAN node of the robot over
// the chosen buses (the user-space virtual bus, or SocketCAN, e.g. vcan inside UML),
// runs a scenario (pushes, faults, duration) in lockstep (one control period per SYNC)
// or in real time (physics paced to the wall clock; the firmware's SYNC is the time
// master), and writes the log and the JSON summary; `--bus inprocess` runs the
// in-process lockstep harness (inprocess.h) instead. See simhost/README.md.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "stride/drivers/bus_map_io.h"
#include "stride/drivers/socketcan_bus.h"
#include "stride/drivers/virtual_bus.h"
#include "stride/sim/inprocess.h"
#include "stride/simhost/lockstep_gate.h"
#include "stride/simhost/plant.h"
#include "stride/simhost/session.h"

using namespace stride;
using namespace stride::simhost;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Sends one operator command to the firmware's control socket (Unix datagram; a
// leading '@' is the abstract namespace) and waits (at most timeout_ms) for its answer:
// the firmware answers "ok queued ..." once the command is in its RT thread's queue.
// In lockstep the simulator does this before it answers the SYNC, so the firmware's
// cycle that reads those answers is the one that takes the command: a fixed cycle,
// whatever the timing. Returns false (and prints why) without an "ok" answer.
bool send_control(const std::string& path, const std::string& text, int timeout_ms) {
  if (path.empty()) return true;
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un self{};
  self.sun_family = AF_UNIX;  // autobind an abstract address so the firmware can answer
  if (::bind(fd, reinterpret_cast<sockaddr*>(&self), sizeof(sa_family_t)) != 0) {
    ::close(fd);
    return false;
  }
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::size_t n = std::min(path.size(), sizeof(a.sun_path) - 1);
  std::memcpy(a.sun_path, path.data(), n);
  if (path[0] == '@') a.sun_path[0] = '\0';
  const socklen_t len =
      static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + n + (path[0] == '@' ? 0 : 1));
  bool ok = ::sendto(fd, text.data(), text.size(), 0, reinterpret_cast<sockaddr*>(&a), len) >= 0;
  char buf[256] = {};
  if (ok) {
    pollfd p{fd, POLLIN, 0};
    ok = ::poll(&p, 1, timeout_ms) > 0;
    const ssize_t r = ok ? ::recv(fd, buf, sizeof buf - 1, 0) : -1;
    ok = r >= 2 && std::strncmp(buf, "ok", 2) == 0;
  }
  ::close(fd);
  if (!ok)
    std::fprintf(stderr, "stride-sim: operator command \"%s\" to %s: %s\n", text.c_str(), path.c_str(),
                 buf[0] != 0 ? buf : "no answer");
  return ok;
}

std::string command_text(const CommandSpec& c) {
  switch (c.kind) {
    case CommandSpec::Kind::kStart:
      return "start";
    case CommandSpec::Kind::kStop:
      return "stop";
    case CommandSpec::Kind::kVdes:
      return "vdes " + std::to_string(c.v_des_mps);
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-sim: the Simbody robot and its emulated CAN nodes"};
  std::string scenario_path, bus_kind = "virtual", timing = "lockstep", log_path, summary_path, bus_map_path;
  std::string prefix, control_socket, ready_file, plant_name;
  bool vbus_logical = false, no_frames = false;
  double idle_timeout_s = 10.0;
  app.add_option("scenario", scenario_path, "scenario JSON file (simhost/README.md)")->required();
  app.add_option("--bus", bus_kind,
                 "virtual | socketcan | inprocess (in-process lockstep with the simple PD standing "
                 "controller as the master, for tests and demos)")
      ->check(CLI::IsMember({"virtual", "socketcan", "inprocess"}));
  app.add_option("--timing", timing, "lockstep | realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--bus-map", bus_map_path, "node-to-bus map JSON (default: drivers/config/bus_map.json)");
  app.add_option("--prefix", prefix, "prefix for bus names (virtual bus segments / interfaces)");
  app.add_flag("--vbus-logical", vbus_logical, "virtual bus with logical (modelled) timing, for lockstep");
  app.add_option("--log", log_path, "binary log (tools/simlog/simlog.py reads it)");
  app.add_flag("--no-frames", no_frames, "leave bus traffic out of the log");
  app.add_option("--summary", summary_path, "JSON summary (default: stdout)");
  app.add_option("--control-socket", control_socket,
                 "send the scenario's operator commands to this firmware socket");
  app.add_option(
      "--plant", plant_name,
      "plant profile NAME (simhost/plants/NAME.json) or FILE; replaces the scenario's plant section");
  app.add_option("--idle-timeout", idle_timeout_s, "lockstep: give up after this long without a SYNC [s]");
  app.add_option("--ready-file", ready_file,
                 "write this file once the buses are open and the nodes are up (start the master after it)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);  // stop early, still writing the log and the summary

  Scenario sc;
  std::string err;
  if (!load_scenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-sim: %s\n", err.c_str());
    return 2;
  }
  if (!plant_name.empty() && !load_plant(plant_name, sc.plant, &err)) {
    std::fprintf(stderr, "stride-sim: --plant: %s\n", err.c_str());
    return 2;
  }
  drivers::BusMap map = drivers::default_bus_map();
  if (!bus_map_path.empty() && !drivers::load_bus_map(bus_map_path, map, &err)) {
    std::fprintf(stderr, "stride-sim: bus map %s: %s\n", bus_map_path.c_str(), err.c_str());
    return 2;
  }
  if (bus_kind == "inprocess") {
    SessionOptions so;
    so.log_path = log_path;
    so.log_frames = !no_frames;
    std::string js;
    sim::run_lockstep_in_process(sc, so, {}, map, &js);
    if (summary_path.empty())
      std::printf("%s\n", js.c_str());
    else
      std::ofstream(summary_path) << js << "\n";
    return 0;
  }
  std::vector<std::unique_ptr<drivers::CanBus>> buses;
  std::vector<drivers::CanBus*> ptrs;
  for (int b = 0; b < map.num_buses; ++b) {
    const std::string name = prefix + map.buses[b].name.data();
    std::unique_ptr<drivers::CanBus> bus;
    if (bus_kind == "virtual") {
      drivers::VirtualBusConfig vc;
      vc.bitrate_bps = map.buses[b].bitrate_bps;
      vc.fd = map.buses[b].fd;
      vc.data_bitrate_bps = map.buses[b].data_bitrate_bps;
      vc.timing = vbus_logical ? drivers::VirtualBusConfig::Timing::kLogical
                               : drivers::VirtualBusConfig::Timing::kRealTime;
      bus = drivers::VirtualBus::create(name, vc, "sim", &err);
    } else {
      drivers::SocketCanOptions so;
      so.fd = map.buses[b].fd;
      bus = drivers::SocketCanBus::open(name, so, &err);
    }
    if (!bus) {
      std::fprintf(stderr, "stride-sim: bus %s: %s\n", name.c_str(), err.c_str());
      return 3;
    }
    ptrs.push_back(bus.get());
    buses.push_back(std::move(bus));
  }
  // Lockstep: the nodes see the buses through a gate that releases one whole cycle (up
  // to SYNC k) on every bus at once, handled in bus order (deterministic; lockstep_gate.h).
  const bool lockstep = timing == "lockstep";
  LockstepGate gate(ptrs);
  SessionOptions so;
  so.log_path = log_path;
  so.log_frames = !no_frames;
  so.defer_boot = lockstep;  // boot-ups with the first cycle: the same log whatever the start order
  SimSession session(sc, map, lockstep ? gate.buses() : std::span<drivers::CanBus* const>(ptrs), so);
  if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";
  std::fprintf(stderr, "stride-sim: scenario \"%s\", %d buses (%s), %s timing, %.1f s\n", sc.name.c_str(),
               map.num_buses, bus_kind.c_str(), timing.c_str(), sc.duration_s);
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const double cpu_start = thread_cpu_seconds();
  auto last_sync = clock::now();
  int rc = 0;
  auto forward_commands = [&] {
    for (const CommandSpec& c : session.take_due_commands())
      (void)send_control(control_socket, command_text(c), 2000);
  };
  if (lockstep) {
    // One cycle: wait until SYNC k is held on every bus; forward the operator commands due
    // (acknowledged: queued in the firmware before it can read this cycle's answers);
    // release the cycle; the nodes latch, sample and answer (bus order); integrate.
    // Ends at the scenario's end, or when the master stops the nodes (NMT stop to all on
    // every bus: the firmware's shutdown), or (an error) after idle_timeout_s without SYNC.
    while (!session.finished() && !g_stop) {
      if (gate.cycle_ready()) {
        forward_commands();
        gate.release_cycle();
        const int periods = session.poll();
        last_sync = clock::now();
        for (int i = 0; i < periods && !session.finished(); ++i) session.advance_period();
        continue;
      }
      if (gate.master_stopped()) {
        gate.release_all();
        (void)session.poll();
        std::fprintf(stderr, "stride-sim: the master stopped the nodes (NMT stop): ending the run\n");
        break;
      }
      if (std::chrono::duration<double>(clock::now() - last_sync).count() > idle_timeout_s) {
        std::fprintf(stderr, "stride-sim: no SYNC for %.1f s: the master is gone; stopping\n",
                     idle_timeout_s);
        rc = 4;
        break;
      }
      (void)gate.wait_and_pump(20000000);  // 20 ms (a frame ends the wait at once)
    }
    if (session.finished())
      std::fprintf(stderr, "stride-sim: scenario finished at t = %.4f s; the nodes stop answering\n",
                   session.world().time_s());
  } else {
    // Real time: physics follows the wall clock; SYNCs are handled when they arrive
    // (sampled at the physics time then, within one integration step).
    const auto t0 = clock::now();
    while (!session.finished() && !g_stop) {
      forward_commands();
      if (session.poll() > 0) last_sync = clock::now();
      if (session.nodes().master_stopped()) {
        std::fprintf(stderr, "stride-sim: the master stopped the nodes (NMT stop): ending the run\n");
        break;
      }
      const double now_s = std::chrono::duration<double>(clock::now() - t0).count();
      session.advance_to(now_s);
      (void)ptrs[0]->wait_readable(200000);  // 0.2 ms
    }
  }
  session.set_wall_time(std::chrono::duration<double>(clock::now() - t_start).count(),
                        thread_cpu_seconds() - cpu_start);
  session.close_log();
  const std::string js = session.summary_json();
  if (summary_path.empty()) {
    std::printf("%s\n", js.c_str());
  } else {
    std::ofstream(summary_path) << js << "\n";
  }
  for (int b = 0; b < map.num_buses && bus_kind == "virtual"; ++b)
    drivers::VirtualBus::unlink(prefix + map.buses[b].name.data());
  return rc;
}
