// stride-jitter: runs the real firmware loop (FirmwareCycle + run_realtime, the
// RT set-up of stride-firmware) for N seconds against a robot on CAN, then
// cyclictest (rt-tests) at the same period, priority and CPU in the same run,
// and reports wake-up latency and cycle compute time (p50/p99/p99.9/max), the
// overrun count, and the ratio to cyclictest.
//
// The robot: --robot fake (default until simhost's emulated nodes land): the
// firmware library's FakeNodes adapter on in-process buses, answered by a
// non-RT responder thread. The firmware's side is exactly what runs on the robot
// except that the buses are in-process instead of SocketCAN.
#include <pthread.h>
#include <sched.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "stride/firmware/can_robot_io.h"
#include "stride/firmware/compute_floor.h"
#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/cycle.h"
#include "stride/firmware/fake_nodes.h"
#ifdef STRIDE_JITTER_HAVE_SIM
#include "stride/drivers/bus_map.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"
#endif
#ifdef STRIDE_FIRMWARE_HAVE_TABLES
#include "stride/firmware/core_tables.h"
#endif
#include "stride/firmware/rt.h"
#ifdef STRIDE_FIRMWARE_HAVE_CORE
#include "stride/firmware/core_stand.h"
#include "stride/firmware/core_walk.h"
#endif
#if defined(STRIDE_FIRMWARE_HAVE_CORE) && defined(STRIDE_FIRMWARE_HAVE_TABLES)
#include "stride/firmware/walk_replay.h"
#endif

namespace fw = stride::firmware;

namespace {

#ifdef STRIDE_FIRMWARE_HAVE_CORE
using WalkTelemetry = fw::WalkTelemetry;
#else
struct WalkTelemetry {  // no core walk controller in this build: nothing changes phase
  int phase = 0;
};
#endif

struct CyclictestResult {
  bool ok = false;
  std::string error;
  fw::Percentiles latency_us;
  std::uint64_t samples = 0;
  std::uint64_t overflows = 0;
};

// Runs cyclictest with a histogram and reads percentiles from it (1 us buckets).
CyclictestResult run_cyclictest(int period_us, int priority, int cpu, double duration_s) {
  CyclictestResult r;
  const std::string hist = "/tmp/stride-jitter-cyclictest-" + std::to_string(::getpid()) + ".hist";
  const long loops = static_cast<long>(duration_s * 1e6 / period_us);
  std::ostringstream cmd;
  cmd << "cyclictest -q -m -t1 -p" << priority << " -i" << period_us << " -l" << loops << " -h 20000 --histfile=" << hist;
  if (cpu >= 0) cmd << " -a" << cpu;
  cmd << " > /dev/null 2>&1";
  const int rc = std::system(cmd.str().c_str());
  if (rc != 0) {
    r.error = "cyclictest failed (exit " + std::to_string(WEXITSTATUS(rc)) + "): " + cmd.str();
    return r;
  }
  std::ifstream in(hist);
  if (!in) {
    r.error = "no histogram from cyclictest";
    return r;
  }
  std::vector<std::uint64_t> counts;
  std::string line;
  double max_us = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      unsigned long long v = 0;
      if (std::sscanf(line.c_str(), "# Max Latencies: %llu", &v) == 1) max_us = static_cast<double>(v);
      if (std::sscanf(line.c_str(), "# Histogram Overflows: %llu", &v) == 1) r.overflows = v;
      continue;
    }
    unsigned long bucket = 0;
    unsigned long long n = 0;
    if (std::sscanf(line.c_str(), "%lu %llu", &bucket, &n) == 2) {
      if (counts.size() <= bucket) counts.resize(bucket + 1, 0);
      counts[bucket] = n;
    }
  }
  std::remove(hist.c_str());
  std::uint64_t total = r.overflows;
  for (auto c : counts) total += c;
  r.samples = total;
  if (total == 0) {
    r.error = "empty cyclictest histogram";
    return r;
  }
  auto pct = [&](double q) {
    const double target = q * static_cast<double>(total);
    double acc = 0;
    for (std::size_t b = 0; b < counts.size(); ++b) {
      acc += static_cast<double>(counts[b]);
      if (acc >= target) return static_cast<double>(b);
    }
    return max_us;
  };
  r.latency_us.p50 = pct(0.5);
  r.latency_us.p99 = pct(0.99);
  r.latency_us.p999 = pct(0.999);
  r.latency_us.max = max_us;
  r.latency_us.n = total;
  r.ok = true;
  return r;
}

// Times the firmware cycle's bus phases (read + decode, encode + write) so that the
// compute figure can be split into bus I/O and the rest (estimation, supervision,
// control, logging). Preallocated; add() is RT-safe.
class TimedRobotIo final : public fw::RobotIo {
 public:
  TimedRobotIo(fw::RobotIo& inner, std::size_t capacity) : inner_(inner) {
    read_ns_.reserve(capacity);
    write_ns_.reserve(capacity);
  }
  void read(std::int64_t now_ns, fw::Measurements& m) noexcept override {
    const std::int64_t t0 = fw::monotonic_ns();
    inner_.read(now_ns, m);
    add(read_ns_, fw::monotonic_ns() - t0);
  }
  void write(std::int64_t now_ns, const fw::ActuatorCommands& c) noexcept override {
    const std::int64_t t0 = fw::monotonic_ns();
    inner_.write(now_ns, c);
    add(write_ns_, fw::monotonic_ns() - t0);
  }
  [[nodiscard]] const std::vector<std::int32_t>& read_ns() const noexcept { return read_ns_; }
  [[nodiscard]] const std::vector<std::int32_t>& write_ns() const noexcept { return write_ns_; }

 private:
  static void add(std::vector<std::int32_t>& v, std::int64_t ns) noexcept {
    if (v.size() < v.capacity()) v.push_back(static_cast<std::int32_t>(std::min<std::int64_t>(ns, INT32_MAX)));
  }
  fw::RobotIo& inner_;
  std::vector<std::int32_t> read_ns_, write_ns_;
};

// Times the controller's step (estimation + coordinator + low level in walk mode).
// With the core walk controller's telemetry it also marks the phase-change cycles
// (lift-off, touchdown, aborted swing): the lift-off cycle runs the coordinator twice.
class TimedController final : public fw::ModeController {
 public:
  /// `cycles_read`: the bus-read timings, whose count numbers the cycles (for the CSV).
  TimedController(fw::ModeController& inner, std::size_t capacity, const WalkTelemetry* tel = nullptr,
                  const std::vector<std::int32_t>* cycles_read = nullptr)
      : inner_(inner), tel_(tel), cycles_read_(cycles_read) {
    step_ns_.reserve(capacity);
    phase_change_.reserve(capacity);
    cycle_.reserve(capacity);
  }
  [[nodiscard]] const char* name() const noexcept override { return inner_.name(); }
  [[nodiscard]] bool is_adapter() const noexcept override { return inner_.is_adapter(); }
  void enter(const fw::ControlContext& ctx, const fw::Torques& tau_last) noexcept override { inner_.enter(ctx, tau_last); }
  [[nodiscard]] stride::core::Status step(const fw::ControlContext& ctx, fw::Torques& tau_out) noexcept override {
    const auto phase_before = tel_ ? tel_->phase : decltype(tel_->phase){};
    const std::int64_t t0 = fw::monotonic_ns();
    const stride::core::Status st = inner_.step(ctx, tau_out);
    const std::int64_t dt = fw::monotonic_ns() - t0;
    if (step_ns_.size() < step_ns_.capacity()) {
      step_ns_.push_back(static_cast<std::int32_t>(std::min<std::int64_t>(dt, INT32_MAX)));
      phase_change_.push_back(tel_ != nullptr && tel_->phase != phase_before ? 1 : 0);
      cycle_.push_back(cycles_read_ != nullptr && !cycles_read_->empty() ? static_cast<std::int32_t>(cycles_read_->size() - 1) : -1);
    }
    return st;
  }
  void request_stop() noexcept override { inner_.request_stop(); }
  [[nodiscard]] bool stopped() const noexcept override { return inner_.stopped(); }
  void warm(const fw::ControlContext& next) noexcept override { inner_.warm(next); }
  [[nodiscard]] const std::vector<std::int32_t>& step_ns() const noexcept { return step_ns_; }
  /// Per step: 1 if the walk phase changed in it (needs the telemetry), else 0.
  [[nodiscard]] const std::vector<std::uint8_t>& phase_change() const noexcept { return phase_change_; }
  /// Per step: the firmware cycle it ran in (-1 without `cycles_read`).
  [[nodiscard]] const std::vector<std::int32_t>& cycle() const noexcept { return cycle_; }

 private:
  fw::ModeController& inner_;
  const WalkTelemetry* tel_;
  const std::vector<std::int32_t>* cycles_read_;
  std::vector<std::int32_t> step_ns_, cycle_;
  std::vector<std::uint8_t> phase_change_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-jitter: firmware loop timing against a robot on CAN, beside cyclictest"};
  std::string config_path = STRIDE_FW_DEFAULT_CONFIG_PATH;
  double duration_s = 10.0;
  int priority = -1, cpu = -2;
  bool no_cyclictest = false, walk = false;
  double floor_us = 20.0;
#ifdef STRIDE_JITTER_HAVE_SIM
  std::string robot = "sim";
#else
  std::string robot = "fake";
#endif
  std::string json_path, cycles_csv, stand_kind = "core";
  app.add_option("-c,--config", config_path, "firmware configuration (buses are replaced by in-process buses)");
  app.add_option("-d,--duration", duration_s, "seconds of firmware loop (and again of cyclictest)");
  app.add_option("-p,--priority", priority, "SCHED_FIFO priority (default: the configuration's rt.priority)");
  app.add_option("--cpu", cpu, "CPU for the RT thread and cyclictest (default: rt.cpu; -1 = none)");
  app.add_option("--robot", robot, "robot behind the buses: sim (simhost in real time, its own thread) or fake (FakeNodes adapter)")
      ->check(CLI::IsMember({"sim", "fake"}));
  app.add_flag("--walk", walk, "send start walking once standing (exercises the walk mode)");
  app.add_flag("--no-cyclictest", no_cyclictest, "skip the cyclictest reference run");
  int warm_lead_us = -1;
  app.add_option("--warm-lead-us", warm_lead_us,
                 "wake this long before each period to warm the controller's caches (default: the configuration's "
                 "rt.warm_lead_us; 0 = off)")
      ->check(CLI::Range(0, 1000));
  bool busy_poll = false;
  app.add_flag("--busy-poll", busy_poll,
               "keep the RT CPU out of idle: a SCHED_IDLE thread spins there (no memory traffic) for the whole run, "
               "as idle=poll would on the robot; on a VM an idle vCPU is halted and its core lent out");
  bool no_replay = false;
  app.add_flag("--no-replay", no_replay,
               "with --walk: skip the real-time replay of the recorded walk without the simulator");
  app.add_option("--floor-us", floor_us,
                 "compute-floor kernels of 0.5x/1x/2x this many us beside the firmware (0 = none; see compute_floor.h)")
      ->check(CLI::Range(0.0, 1000.0));
  // Off by default: on the firmware's CPU a chase through more than a few tens of KiB
  // evicts the firmware's own cache lines every cycle (its median doubled with 2 MiB).
  std::vector<int> floor_mem_kib;
  app.add_option("--floor-mem-kib", floor_mem_kib,
                 "memory-floor kernels (MemoryFloor, compute_floor.h) of --floor-us each, over these working "
                 "sets (KiB; they share the firmware's caches: use a separate run)")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--json", json_path, "write the figures as JSON to this file");
  app.add_option("--cycles-csv", cycles_csv, "write every cycle's timings (ns) to this CSV file");
  app.add_option("--stand", stand_kind, "stand controller: core (estimator + low level) or posture (joint PD adapter)")
      ->check(CLI::IsMember({"core", "posture"}));
  CLI11_PARSE(app, argc, argv);

  const bool replay = !no_replay;
  auto loaded = fw::load_config(config_path);
  if (!loaded.config) {
    std::fprintf(stderr, "stride-jitter: %s\n", loaded.error.message().c_str());
    return 2;
  }
  fw::FirmwareConfig cfg = *loaded.config;
  for (auto& b : cfg.buses) b.kind = fw::BusKind::kInProcess;
  if (priority > 0) cfg.rt.priority = priority;
  if (cpu != -2) cfg.rt.cpu = cpu;
  if (warm_lead_us >= 0) cfg.rt.warm_lead_us = static_cast<std::uint32_t>(warm_lead_us);
  const int period_us = static_cast<int>(cfg.period_ns / 1000);

  fw::RtSetupReport rt;
  fw::setup_rt_process(cfg.rt, rt);

  fw::fake::FakeNodes nodes(cfg);
  fw::CanRobotIo io;
  auto buses = nodes.firmware_buses();
#ifdef STRIDE_JITTER_HAVE_SIM
  // The simulator: simhost's session on the robot side of the same in-process hubs
  // (FakeNodes' robot endpoints), paced to the wall clock in its own thread.
  std::unique_ptr<stride::simhost::SimSession> session;
  if (robot == "sim") {
    stride::simhost::Scenario sc;
    std::string serr;
    const std::string text = "{\"name\": \"jitter-stand\", \"duration_s\": " + std::to_string(duration_s + 10.0) + "}";
    if (!stride::simhost::parseScenario(text, "stride-jitter", sc, &serr)) {
      std::fprintf(stderr, "stride-jitter: %s\n", serr.c_str());
      return 2;
    }
    std::vector<stride::drivers::CanBus*> sim_buses;
    for (std::size_t b = 0; b < cfg.buses.size(); ++b) sim_buses.push_back(&nodes.robot_bus(static_cast<int>(b)));
    session = std::make_unique<stride::simhost::SimSession>(sc, stride::drivers::default_bus_map(), sim_buses);
    // simhost's nodes beat only while the world advances (not on the hoist): accept the boot-up heartbeat.
    cfg.limits.heartbeat_timeout_ns = 60'000'000'000;
  }
#endif
  if (io.configure(cfg, buses) != stride::core::Status::kOk || io.activate() != stride::core::Status::kOk) {
    std::fprintf(stderr, "stride-jitter: cannot configure the node I/O\n");
    return 3;
  }
  fw::PostureHoldAdapter posture(cfg, "stand posture-hold adapter");
  fw::ModeController* stand_ctrl = &posture;
#ifdef STRIDE_FIRMWARE_HAVE_CORE
#ifdef STRIDE_FIRMWARE_HAVE_TABLES
  auto core_tables = std::make_unique<fw::CoreTables>();
  fw::load_core_tables(*core_tables);
  auto core_stand = std::make_unique<fw::CoreStandController>(core_tables->standing_ready ? &core_tables->standing_ctrl : nullptr);
#else
  auto core_stand = std::make_unique<fw::CoreStandController>();
#endif
  if (stand_kind == "core") stand_ctrl = core_stand.get();
  // A standing posture (bent knees) so that the core chain has a well-posed robot to work on.
  for (int s = 0; s < 2; ++s) {
    nodes.q_raw[s * 4 + 1] = -0.25;
    nodes.q_raw[s * 4 + 3] = 0.5;
  }
#endif
  fw::PostureHoldAdapter walk_adapter(cfg, "walk posture-hold adapter (no coordinator built in)");
  fw::ModeController* walk_ctrl = &walk_adapter;
  const std::uint64_t n_cycles_planned = static_cast<std::uint64_t>(duration_s * 1e9 / static_cast<double>(cfg.period_ns));
#if defined(STRIDE_FIRMWARE_HAVE_CORE) && defined(STRIDE_FIRMWARE_HAVE_TABLES)
  std::unique_ptr<fw::CoreWalkController> core_walk;
  std::unique_ptr<fw::WalkRecorder> walk_recorder;
  if (core_tables->walking_ready) {
    core_walk = std::make_unique<fw::CoreWalkController>(&core_tables->coordinator, cfg.walk);
    walk_ctrl = core_walk.get();
    if (walk && replay) {
      // Records what the walk controller is fed (reserved: no allocation in the RT thread).
      walk_recorder = std::make_unique<fw::WalkRecorder>(*core_walk, n_cycles_planned + 16);
      walk_ctrl = walk_recorder.get();
    }
  }
#endif
  if (walk) std::fprintf(stderr, "stride-jitter: walk controller: %s\n", walk_ctrl->name());
  fw::Logger logger(cfg.log_ring_records);
  std::string err;
  if (!logger.start("", err)) return 4;
  fw::SpscRing<fw::Command> commands(64);
  std::atomic<bool> estop{false};
  fw::SeqLock<fw::StatusSnapshot> status;
  const std::uint64_t n_cycles = static_cast<std::uint64_t>(duration_s * 1e9 / static_cast<double>(cfg.period_ns));
  TimedRobotIo timed_io(io, n_cycles + 16);
  fw::FirmwareCycle cycle;
  fw::CycleResources res;
  res.io = &timed_io;
  const WalkTelemetry* walk_tel = nullptr;
#if defined(STRIDE_FIRMWARE_HAVE_CORE) && defined(STRIDE_FIRMWARE_HAVE_TABLES)
  if (core_walk) walk_tel = &core_walk->telemetry();
#endif
  TimedController timed_walk(*walk_ctrl, n_cycles + 16, walk_tel, &timed_io.read_ns());
  res.stand = stand_ctrl;
  res.walk = &timed_walk;
  res.commands = &commands;
  res.estop = &estop;
  res.status = &status;
  res.log = &logger;
  res.tables_status = stride::core::Status::kOk;
  if (cycle.configure(cfg, res) != stride::core::Status::kOk) return 5;

  std::atomic<bool> stop{false};
  std::atomic<bool> done{false};
  // The robot: a non-RT responder thread answering every SYNC as it arrives.
  std::thread responder([&] {
    // The robot stand-in answers at one priority below the firmware (a real-time simulator
    // would), so that the in-process hub's mutex is never held by a preempted SCHED_OTHER thread.
    fw::RtConfig rc = cfg.rt;
    rc.priority = cfg.rt.priority > 1 ? cfg.rt.priority - 1 : 1;
    rc.cpu = cfg.rt.cpu == 0 ? 1 : (cfg.rt.cpu > 0 ? 0 : -1);  // the other CPU of this 2-core machine
    rc.stack_prefault_bytes = 0;
    fw::RtSetupReport ignored;
    fw::setup_rt_thread(rc, ignored);
#ifdef STRIDE_JITTER_HAVE_SIM
    if (session) {
      // The simulator polls its buses on its own 250 us clock instead of waiting on them:
      // a waiting reader makes every firmware write wake it (a futex wake and an
      // inter-processor interrupt, ~20 us of the firmware's cycle on this VM), which no
      // robot's drives cost the firmware (on the robot the drives are across the wire).
      const std::int64_t t0 = fw::monotonic_ns();
      constexpr std::int64_t kPollNs = 250'000;
      timespec next{};
      clock_gettime(CLOCK_MONOTONIC, &next);
      while (!done.load()) {
        next.tv_nsec += kPollNs;
        if (next.tv_nsec >= 1'000'000'000) {
          next.tv_nsec -= 1'000'000'000;
          ++next.tv_sec;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
        session->poll();
        session->advanceTo(static_cast<double>(fw::monotonic_ns() - t0) * 1e-9);
        if (walk && status.read().mode == fw::Mode::kStand) {
          fw::Command c;
          c.kind = fw::CommandKind::kStartWalking;
          (void)commands.push(c);
        }
      }
      return;
    }
#endif
    while (!done.load()) {
      (void)nodes.robot_bus(0).wait_readable(2'000'000);
      nodes.step();
      if (walk && status.read().mode == fw::Mode::kStand) {
        fw::Command c;
        c.kind = fw::CommandKind::kStartWalking;
        (void)commands.push(c);
      }
    }
  });

  fw::TimingRecorder rec(n_cycles + 16);
  fw::LoopStats stats;
  // The compute floor (compute_floor.h): fixed ALU kernels of 0.5x, 1x and 2x
  // --floor-us, run back to back by a thread on the firmware's CPU and priority,
  // half a period after each firmware cycle, for the whole run: the machine's
  // compute-time tail for work of that size, beside the firmware, in the same run.
  std::atomic<std::int64_t> rt_start_ns{0};
  constexpr int kFloorSizes = 3;
  const double floor_scale[kFloorSizes] = {0.5, 1.0, 2.0};
  std::vector<std::int32_t> floor_ns[kFloorSizes];
  fw::ComputeFloor floor_kernel[kFloorSizes];
  // Memory floors: the same slot, --floor-us each, over working sets like a controller's.
  std::vector<std::unique_ptr<fw::MemoryFloor>> mem_kernel;
  std::vector<std::vector<std::int32_t>> mem_ns;
  if (floor_us > 0) {
    for (int kib : floor_mem_kib) {
      mem_kernel.push_back(std::make_unique<fw::MemoryFloor>(static_cast<std::size_t>(kib) * 1024));
      mem_ns.emplace_back();
      mem_ns.back().reserve(n_cycles + 16);
    }
  }
  std::thread floor_thread;
  if (floor_us > 0) {
    for (auto& v : floor_ns) v.reserve(n_cycles + 16);
    floor_thread = std::thread([&] {
      fw::RtConfig rc = cfg.rt;
      rc.stack_prefault_bytes = 0;
      fw::RtSetupReport ignored;
      fw::setup_rt_thread(rc, ignored);
      for (int k = 0; k < kFloorSizes; ++k)
        floor_kernel[k].calibrate(static_cast<std::int64_t>(floor_us * 1e3 * floor_scale[k]));
      for (auto& m : mem_kernel) m->calibrate(static_cast<std::int64_t>(floor_us * 1e3));
      std::int64_t t0 = 0;
      while ((t0 = rt_start_ns.load()) == 0 && !done.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      for (std::uint64_t c = 1; c <= n_cycles && !done.load(); ++c) {
        const std::int64_t at = t0 + static_cast<std::int64_t>(c) * cfg.period_ns + cfg.period_ns / 2;
        const timespec ts = fw::to_timespec(at);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        for (int k = 0; k < kFloorSizes; ++k)
          floor_ns[k].push_back(static_cast<std::int32_t>(floor_kernel[k].timed_run_ns(static_cast<double>(c))));
        for (std::size_t k = 0; k < mem_kernel.size(); ++k)
          mem_ns[k].push_back(
              static_cast<std::int32_t>(std::min<std::int64_t>(mem_kernel[k]->timed_run_ns(), INT32_MAX)));
      }
    });
  }

  // --busy-poll: the spinner runs whenever the RT thread sleeps; the RT thread preempts it.
  std::atomic<bool> spin_done{false};
  std::thread spinner;
  if (busy_poll) {
    spinner = std::thread([&] {
      if (cfg.rt.cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cfg.rt.cpu, &set);
        (void)pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      }
      sched_param sp{};
      (void)pthread_setschedparam(pthread_self(), SCHED_IDLE, &sp);
      while (!spin_done.load(std::memory_order_relaxed)) {
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
      }
    });
  }
  std::thread rt_thread([&] {
    fw::setup_rt_thread(cfg.rt, rt);
    (void)cycle.activate(fw::monotonic_ns());
    rt_start_ns.store(fw::monotonic_ns());
    stats = fw::run_realtime(cycle, cfg.period_ns, stop, n_cycles, &rec, rt.degraded(),
                             static_cast<std::int64_t>(cfg.rt.warm_lead_us) * 1000);
    cycle.deactivate(fw::monotonic_ns());
  });
  rt_thread.join();
  done.store(true);
  responder.join();
  if (floor_thread.joinable()) floor_thread.join();
  logger.stop();
  for (const auto& w : rt.warnings) std::fprintf(stderr, "stride-jitter: warning: %s\n", w.c_str());

  const fw::Percentiles lat = fw::percentiles(rec.latency_ns());
  const fw::Percentiles comp = fw::percentiles(rec.compute_ns());
  const fw::Percentiles rd = fw::percentiles(timed_io.read_ns());
  const fw::Percentiles wr = fw::percentiles(timed_io.write_ns());
  CyclictestResult ct;
  // The walk controller alone in real time: the recorded walk fed to a fresh walk
  // controller at the same period, priority and CPU, with the simulator stopped.
  // Against the "walk controller" row above: what the real-time simulator on the
  // other core (and the rest of the test rig) adds to the controller's time.
  std::vector<std::int32_t> replay_ns;
  std::size_t replay_mismatches = 0;
#if defined(STRIDE_FIRMWARE_HAVE_CORE) && defined(STRIDE_FIRMWARE_HAVE_TABLES)
  if (walk_recorder && !walk_recorder->steps.empty()) {
    replay_ns.reserve(walk_recorder->steps.size());
    std::thread replay_thread([&] {
      fw::RtSetupReport ignored;
      fw::setup_rt_thread(cfg.rt, ignored);
      std::int64_t next = fw::monotonic_ns();
      const fw::ReplayResult rr = fw::replay_walk(
          *walk_recorder, cfg.walk, 1,
          [&](int, std::size_t, const std::function<void()>& run_warm, const std::function<void()>& run_step) {
            next += cfg.period_ns;
            // The same wait and warm-up as the loop's (rt.warm_lead_us).
            std::int64_t t0 = 0;
            (void)fw::wait_for_period(next, static_cast<std::int64_t>(cfg.rt.warm_lead_us) * 1000, run_warm, &t0);
            run_step();
            replay_ns.push_back(static_cast<std::int32_t>(std::min<std::int64_t>(fw::monotonic_ns() - t0, INT32_MAX)));
          });
      replay_mismatches = rr.ok ? rr.mismatches : walk_recorder->steps.size();
    });
    replay_thread.join();
  }
#endif
  if (!no_cyclictest) ct = run_cyclictest(period_us, cfg.rt.priority, cfg.rt.cpu, duration_s);
  spin_done.store(true);
  if (spinner.joinable()) spinner.join();

  const auto& trip = cycle.supervisor().last_trip();
  std::printf("stride-jitter: %.1f s at %d us period, SCHED_FIFO %d, CPU %d%s%s, robot=%s (in-process CAN)\n"
              "  stand controller: %s\n",
              duration_s, period_us, cfg.rt.priority, cfg.rt.cpu, rt.degraded() ? " (DEGRADED RT)" : "",
              std::string(busy_poll ? ", busy-poll" : "").append(cfg.rt.warm_lead_us > 0 ? ", cache warm-up" : "").c_str(),
              robot.c_str(),
              stand_ctrl->name());
  std::printf("  final mode %s%s%s; %llu cycles, %llu overruns (max %u in a row), %llu missed periods\n",
              fw::to_string(cycle.mode()), trip.verdict.tripped() ? ", trip: " : "",
              trip.verdict.tripped() ? stride::core::supervisor::to_string(trip.verdict.reason) : "",
              static_cast<unsigned long long>(stats.cycles), static_cast<unsigned long long>(stats.overruns),
              stats.max_consecutive_overruns, static_cast<unsigned long long>(stats.missed_periods));
  std::printf("  %-28s %9s %9s %9s %9s\n", "", "p50 us", "p99 us", "p99.9 us", "max us");
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n", "firmware wake-up latency", lat.p50 * 1e-3, lat.p99 * 1e-3,
              lat.p999 * 1e-3, lat.max * 1e-3);
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n", "firmware cycle compute", comp.p50 * 1e-3, comp.p99 * 1e-3,
              comp.p999 * 1e-3, comp.max * 1e-3);
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n", "  of which bus read+decode", rd.p50 * 1e-3, rd.p99 * 1e-3,
              rd.p999 * 1e-3, rd.max * 1e-3);
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n", "  of which encode+bus write", wr.p50 * 1e-3, wr.p99 * 1e-3,
              wr.p999 * 1e-3, wr.max * 1e-3);
  if (!timed_walk.step_ns().empty()) {
    const fw::Percentiles ws = fw::percentiles(timed_walk.step_ns());
    std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f   (%zu walk cycles)\n", "  of which walk controller", ws.p50 * 1e-3,
                ws.p99 * 1e-3, ws.p999 * 1e-3, ws.max * 1e-3, ws.n);
    // The same steps split by phase change (the lift-off cycle runs the coordinator twice).
    std::vector<std::int32_t> changed, steady;
    for (std::size_t i = 0; i < timed_walk.step_ns().size(); ++i)
      (timed_walk.phase_change()[i] ? changed : steady).push_back(timed_walk.step_ns()[i]);
    if (!changed.empty()) {
      const fw::Percentiles pc = fw::percentiles(changed), ps = fw::percentiles(steady);
      std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f   (%zu cycles)\n", "    walk, phase unchanged", ps.p50 * 1e-3,
                  ps.p99 * 1e-3, ps.p999 * 1e-3, ps.max * 1e-3, ps.n);
      std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f   (%zu lift-off/touchdown cycles)\n", "    walk, phase changes",
                  pc.p50 * 1e-3, pc.p99 * 1e-3, pc.p999 * 1e-3, pc.max * 1e-3, pc.n);
    }
  }
  if (!cycles_csv.empty()) {
    // One row per cycle: wake-up latency, compute and bus phases (ns), and, for the
    // walk cycles, the walk controller's step and its phase-change flag.
    std::ofstream f(cycles_csv);
    f << "cycle,latency_ns,compute_ns,read_ns,write_ns,walk_step_ns,phase_change\n";
    const auto& lv = rec.latency_ns();
    const auto& cv = rec.compute_ns();
    std::vector<std::int32_t> walk_at(lv.size(), -1);
    for (std::size_t k = 0; k < timed_walk.cycle().size(); ++k) {
      const std::int32_t c = timed_walk.cycle()[k];
      if (c >= 0 && static_cast<std::size_t>(c) < walk_at.size()) walk_at[static_cast<std::size_t>(c)] = static_cast<std::int32_t>(k);
    }
    auto at = [](const std::vector<std::int32_t>& v, std::size_t i) { return i < v.size() ? v[i] : -1; };
    for (std::size_t i = 0; i < lv.size(); ++i) {
      f << i << ',' << lv[i] << ',' << cv[i] << ',' << at(timed_io.read_ns(), i) << ',' << at(timed_io.write_ns(), i) << ',';
      if (walk_at[i] >= 0) {
        const auto k = static_cast<std::size_t>(walk_at[i]);
        f << timed_walk.step_ns()[k] << ',' << static_cast<int>(timed_walk.phase_change()[k]) << '\n';
      } else {
        f << ",\n";
      }
    }
  }
  if (!replay_ns.empty()) {
    const fw::Percentiles rp = fw::percentiles(replay_ns);
    std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f   (%zu steps, %s torques)\n", "  walk, RT replay, no sim",
                rp.p50 * 1e-3, rp.p99 * 1e-3, rp.p999 * 1e-3, rp.max * 1e-3, rp.n,
                replay_mismatches == 0 ? "identical" : "MISMATCHED");
  }
  fw::Percentiles floor_p[kFloorSizes];
  if (floor_us > 0) {
    for (int k = 0; k < kFloorSizes; ++k) {
      floor_p[k] = fw::percentiles(floor_ns[k]);
      std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n",
                  (std::string("compute floor, ") + std::to_string(static_cast<int>(floor_us * floor_scale[k])) + " us kernel").c_str(),
                  floor_p[k].p50 * 1e-3, floor_p[k].p99 * 1e-3, floor_p[k].p999 * 1e-3, floor_p[k].max * 1e-3);
    }
  }
  std::vector<fw::Percentiles> mem_p;
  for (std::size_t k = 0; k < mem_kernel.size(); ++k) {
    mem_p.push_back(fw::percentiles(mem_ns[k]));
    const auto& p = mem_p.back();
    std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f\n",
                ("memory floor, " + std::to_string(floor_mem_kib[k]) + " KiB").c_str(), p.p50 * 1e-3,
                p.p99 * 1e-3, p.p999 * 1e-3, p.max * 1e-3);
  }
  double ratio = NAN;
  if (!no_cyclictest) {
    if (ct.ok) {
      std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f   (%llu samples)\n", "cyclictest latency", ct.latency_us.p50,
                  ct.latency_us.p99, ct.latency_us.p999, ct.latency_us.max, static_cast<unsigned long long>(ct.samples));
      ratio = ct.latency_us.p999 > 0 ? (lat.p999 * 1e-3) / ct.latency_us.p999 : NAN;
      std::printf("  p99.9 latency ratio firmware/cyclictest: %.2f (target <= 1.25); compute p99.9 %.1f us (target <= 60)\n",
                  ratio, comp.p999 * 1e-3);
    } else {
      std::printf("  cyclictest: %s\n", ct.error.c_str());
    }
  }
  if (!json_path.empty()) {
    std::ofstream j(json_path);
    j << "{\n  \"duration_s\": " << duration_s << ",\n  \"period_us\": " << period_us << ",\n  \"priority\": "
      << cfg.rt.priority << ",\n  \"cpu\": " << cfg.rt.cpu << ",\n  \"degraded_rt\": " << (rt.degraded() ? "true" : "false")
      << ",\n  \"robot\": \"" << robot << "\",\n  \"stand_controller\": \"" << stand_ctrl->name() << "\",\n  \"cycles\": " << stats.cycles << ",\n  \"overruns\": " << stats.overruns
      << ",\n  \"final_mode\": \"" << fw::to_string(cycle.mode()) << "\",\n  \"wake_latency_us\": {\"p50\": " << lat.p50 * 1e-3
      << ", \"p99\": " << lat.p99 * 1e-3 << ", \"p999\": " << lat.p999 * 1e-3 << ", \"max\": " << lat.max * 1e-3
      << "},\n  \"compute_us\": {\"p50\": " << comp.p50 * 1e-3 << ", \"p99\": " << comp.p99 * 1e-3 << ", \"p999\": "
      << comp.p999 * 1e-3 << ", \"max\": " << comp.max * 1e-3 << "}";
    if (ct.ok)
      j << ",\n  \"cyclictest_latency_us\": {\"p50\": " << ct.latency_us.p50 << ", \"p99\": " << ct.latency_us.p99
        << ", \"p999\": " << ct.latency_us.p999 << ", \"max\": " << ct.latency_us.max << "},\n  \"p999_ratio\": " << ratio;
    if (floor_us > 0) {
      j << ",\n  \"compute_floor_us\": [";
      for (int k = 0; k < kFloorSizes; ++k)
        j << (k ? ", " : "") << "{\"kernel_us\": " << floor_us * floor_scale[k] << ", \"p50\": " << floor_p[k].p50 * 1e-3
          << ", \"p99\": " << floor_p[k].p99 * 1e-3 << ", \"p999\": " << floor_p[k].p999 * 1e-3
          << ", \"max\": " << floor_p[k].max * 1e-3 << "}";
      j << "]";
      j << ",\n  \"memory_floor_us\": [";
      for (std::size_t k = 0; k < mem_p.size(); ++k)
        j << (k ? ", " : "") << "{\"working_set_kib\": " << floor_mem_kib[k]
          << ", \"p50\": " << mem_p[k].p50 * 1e-3 << ", \"p99\": " << mem_p[k].p99 * 1e-3
          << ", \"p999\": " << mem_p[k].p999 * 1e-3 << ", \"max\": " << mem_p[k].max * 1e-3 << "}";
      j << "]";
    }
    j << "\n}\n";
  }
  return 0;
}
