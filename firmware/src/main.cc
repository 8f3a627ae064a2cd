// stride-firmware: the deployed 400 Hz program. See firmware/README.md.
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "stride/firmware/assembly.h"
#include "stride/firmware/bus_factory.h"
#include "stride/firmware/config.h"
#include "stride/firmware/control_socket.h"
#include "stride/firmware/cycle.h"
#include "stride/firmware/log.h"
#include "stride/firmware/rt.h"

namespace fw = stride::firmware;

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-firmware: the Stride walking controller's real-time program"};
  std::string config_path = "/etc/stride/stride-firmware.json";
  bool check_only = false, lockstep = false, no_rt = false;
  double duration_s = 0.0;
  std::string log_override, socket_override, stand_kind = "core";
  app.add_option("-c,--config", config_path, "configuration file (JSON)");
  app.add_flag("--check", check_only, "validate the configuration and exit");
  app.add_flag("--lockstep", lockstep, "lockstep with the simulator: each cycle waits for its step");
  app.add_flag("--no-rt", no_rt, "skip mlockall/SCHED_FIFO/affinity (development)");
  app.add_option("--duration", duration_s, "stop after this many seconds (0 = until SIGINT/SIGTERM)");
  app.add_option("--log", log_override, "log file (overrides the configuration)");
  app.add_option("--socket", socket_override, "control socket path (overrides the configuration)");
  app.add_option("--stand", stand_kind,
                 "stand controller: core (estimator + low level) or posture (joint PD adapter)")
      ->check(CLI::IsMember({"core", "posture"}));
  CLI11_PARSE(app, argc, argv);

  const fw::ConfigResult loaded = fw::load_config(config_path);
  if (!loaded.config) {
    std::fprintf(stderr, "stride-firmware: configuration refused: %s\n", loaded.error.message().c_str());
    return 2;
  }
  fw::FirmwareConfig cfg = *loaded.config;
  if (!log_override.empty()) cfg.log_path = log_override;
  if (!socket_override.empty()) cfg.control_socket = socket_override;
  if (check_only) {
    std::printf("%s: ok (%zu buses, %zu nodes, period %.3f ms, v_des %.2f m/s)\n", config_path.c_str(),
                cfg.buses.size(), cfg.nodes.size(), static_cast<double>(cfg.period_ns) * 1e-6, cfg.v_des_mps);
    return 0;
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  fw::RtSetupReport rt;
  if (!no_rt) fw::setup_rt_process(cfg.rt, rt);

  std::vector<std::unique_ptr<stride::drivers::CanBus>> owned;
  std::vector<stride::drivers::CanBus*> buses;
  for (const fw::BusConfig& b : cfg.buses) {
    std::string err;
    auto bus = fw::open_bus(b, err);
    if (!bus) {
      std::fprintf(stderr, "stride-firmware: %s\n", err.c_str());
      return 3;
    }
    buses.push_back(bus.get());
    owned.push_back(std::move(bus));
  }

  fw::Logger logger(cfg.log_ring_records);
  fw::StackOptions opt;
  opt.stand = stand_kind == "posture" ? fw::StandKind::kPosture : fw::StandKind::kPolicy;
  opt.log = &logger;
  fw::FirmwareStack stack;
  if (stack.configure(cfg, buses, opt) != stride::core::Status::kOk) {
    std::fprintf(stderr, "stride-firmware: %s\n", stack.error().c_str());
    return 3;
  }
  std::fprintf(
      stderr,
      "stride-firmware: %s\nstride-firmware: stand controller: %s\nstride-firmware: walk controller: %s\n",
      stack.tables().check.note.c_str(), stack.stand().name(), stack.walk().name());

  // Non-RT threads: logger, control socket.
  std::string err;
  if (!logger.start(cfg.log_path, err)) {
    std::fprintf(stderr, "stride-firmware: log: %s\n", err.c_str());
    return 4;
  }
  fw::ControlServer control(stack.commands(), stack.estop(), stack.status());
  if (!control.start(cfg.control_socket, err)) {
    std::fprintf(stderr, "stride-firmware: control socket: %s\n", err.c_str());
    return 4;
  }
  fw::FirmwareCycle& cycle = stack.cycle();
  fw::CanRobotIo& io = stack.io();
  if (io.activate() != stride::core::Status::kOk)
    std::fprintf(stderr, "stride-firmware: warning: NMT start not sent on every bus\n");

  const std::uint64_t max_cycles =
      duration_s > 0.0 ? static_cast<std::uint64_t>(duration_s * 1e9 / static_cast<double>(cfg.period_ns))
                       : 0;
  fw::LoopStats stats;
  std::thread rt_thread([&] {
    if (!no_rt) fw::setup_rt_thread(cfg.rt, rt);
    for (const std::string& w : rt.warnings)
      std::fprintf(stderr, "stride-firmware: warning: %s (degraded mode)\n", w.c_str());
    if (cfg.rt.require_rt && rt.degraded()) {
      std::fprintf(stderr, "stride-firmware: rt.require_rt is set and RT setup was refused: not starting\n");
      return;
    }
    (void)cycle.activate(lockstep ? 0 : fw::monotonic_ns());
    if (lockstep) {
      // 1 s per step at most; 5 in a row and the simulator has gone: end (the supervisor has
      // safe-stopped on the overruns by then) rather than wait out a timeout per cycle.
      stats = fw::run_lockstep(cycle, io, cfg.period_ns, g_stop, max_cycles, 1'000'000'000, nullptr, 5);
    } else {
      stats = fw::run_realtime(cycle, cfg.period_ns, g_stop, max_cycles, nullptr, rt.degraded() || no_rt,
                               static_cast<std::int64_t>(cfg.rt.warm_lead_us) * 1000);
    }
    cycle.deactivate(lockstep ? 0 : fw::monotonic_ns());
  });
  rt_thread.join();
  io.deactivate();
  control.stop();
  logger.stop();
  const auto& tr = cycle.supervisor().last_trip();
  if (stats.clock_lost)
    std::fprintf(
        stderr,
        "stride-firmware: lockstep: the simulator stopped stepping (5 step timeouts in a row): stopped\n");
  std::fprintf(stderr,
               "stride-firmware: %llu cycles, %llu overruns (max %u in a row), max latency %.1f us, max "
               "compute %.1f us, "
               "final mode %s, log dropped %llu%s%s\n",
               static_cast<unsigned long long>(stats.cycles), static_cast<unsigned long long>(stats.overruns),
               stats.max_consecutive_overruns, stats.max_latency_ns * 1e-3, stats.max_compute_ns * 1e-3,
               fw::to_string(cycle.mode()), static_cast<unsigned long long>(logger.dropped()),
               tr.verdict.tripped() ? ", trip: " : "",
               tr.verdict.tripped() ? stride::core::supervisor::to_string(tr.verdict.reason) : "");
  return 0;
}
