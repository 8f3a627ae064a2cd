// stride-jitter: runs the real firmware loop (the firmware stack of assembly.h,
// FirmwareCycle + run_realtime with the RT set-up of stride-firmware) for N
// seconds against a robot on in-process CAN, then cyclictest (rt-tests) at the
// same period, priority and CPU in the same run, and reports wake-up latency and
// cycle compute time (p50/p99/p99.9/max), the overrun count, and the ratio to
// cyclictest.
//
// The robot: --robot sim (default): simhost's session (Simbody world + emulated
// nodes), paced to the wall clock in its own thread; --robot fake: the FakeNodes
// test double (firmware/testing), answered by a responder thread. The firmware's
// side is what runs on the robot except that the buses are in-process.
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

#include "stride/drivers/bus_map.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/cycle.h"
#include "stride/firmware/rt.h"
#include "stride/firmware/testing/compute_floor.h"
#include "stride/firmware/testing/fake_nodes.h"
#include "stride/firmware/testing/walk_replay.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"

namespace fw = stride::firmware;

namespace {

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
  cmd << "cyclictest -q -m -t1 -p" << priority << " -i" << period_us << " -l" << loops
      << " -h 20000 --histfile=" << hist;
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
    if (v.size() < v.capacity())
      v.push_back(static_cast<std::int32_t>(std::min<std::int64_t>(ns, INT32_MAX)));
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
  TimedController(fw::ModeController& inner, std::size_t capacity, const fw::WalkTelemetry* tel = nullptr,
                  const std::vector<std::int32_t>* cycles_read = nullptr)
      : inner_(inner), tel_(tel), cycles_read_(cycles_read) {
    step_ns_.reserve(capacity);
    phase_change_.reserve(capacity);
    cycle_.reserve(capacity);
  }
  [[nodiscard]] const char* name() const noexcept override { return inner_.name(); }
  [[nodiscard]] bool is_adapter() const noexcept override { return inner_.is_adapter(); }
  void enter(const fw::ControlContext& ctx, const fw::Torques& tau_last) noexcept override {
    inner_.enter(ctx, tau_last);
  }
  [[nodiscard]] stride::core::Status step(const fw::ControlContext& ctx,
                                          fw::Torques& tau_out) noexcept override {
    const auto phase_before = tel_ ? tel_->phase : decltype(tel_->phase){};
    const std::int64_t t0 = fw::monotonic_ns();
    const stride::core::Status st = inner_.step(ctx, tau_out);
    const std::int64_t dt = fw::monotonic_ns() - t0;
    if (step_ns_.size() < step_ns_.capacity()) {
      step_ns_.push_back(static_cast<std::int32_t>(std::min<std::int64_t>(dt, INT32_MAX)));
      phase_change_.push_back(tel_ != nullptr && tel_->phase != phase_before ? 1 : 0);
      cycle_.push_back(cycles_read_ != nullptr && !cycles_read_->empty()
                           ? static_cast<std::int32_t>(cycles_read_->size() - 1)
                           : -1);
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
  const fw::WalkTelemetry* tel_;
  const std::vector<std::int32_t>* cycles_read_;
  std::vector<std::int32_t> step_ns_, cycle_;
  std::vector<std::uint8_t> phase_change_;
};

struct Options {
  std::string config_path = STRIDE_FW_DEFAULT_CONFIG_PATH;
  double duration_s = 10.0;
  int priority = -1, cpu = -2, warm_lead_us = -1;
  bool no_cyclictest = false, walk = false, busy_poll = false, no_replay = false;
  double floor_us = 20.0;
  std::vector<int> floor_mem_kib;
  std::string robot = "sim", json_path, cycles_csv, stand_kind = "core";
};

void add_options(CLI::App& app, Options& o) {
  app.add_option("-c,--config", o.config_path,
                 "firmware configuration (buses are replaced by in-process buses)");
  app.add_option("-d,--duration", o.duration_s, "seconds of firmware loop (and again of cyclictest)");
  app.add_option("-p,--priority", o.priority,
                 "SCHED_FIFO priority (default: the configuration's rt.priority)");
  app.add_option("--cpu", o.cpu, "CPU for the RT thread and cyclictest (default: rt.cpu; -1 = none)");
  app.add_option(
         "--robot", o.robot,
         "robot behind the buses: sim (simhost in real time, its own thread) or fake (FakeNodes test double)")
      ->check(CLI::IsMember({"sim", "fake"}));
  app.add_flag("--walk", o.walk, "send start walking once standing (exercises the walk mode)");
  app.add_flag("--no-cyclictest", o.no_cyclictest, "skip the cyclictest reference run");
  app.add_option(
         "--warm-lead-us", o.warm_lead_us,
         "wake this long before each period to warm the controller's caches (default: the configuration's "
         "rt.warm_lead_us; 0 = off)")
      ->check(CLI::Range(0, 1000));
  app.add_flag(
      "--busy-poll", o.busy_poll,
      "keep the RT CPU out of idle: a SCHED_IDLE thread spins there (no memory traffic) for the whole run, "
      "as idle=poll would on the robot; on a VM an idle vCPU is halted and its core lent out");
  app.add_flag("--no-replay", o.no_replay,
               "with --walk: skip the real-time replay of the recorded walk without the simulator");
  app.add_option("--floor-us", o.floor_us,
                 "compute-floor kernels of 0.5x/1x/2x this many us beside the firmware (0 = none; see "
                 "compute_floor.h)")
      ->check(CLI::Range(0.0, 1000.0));
  // Off by default: on the firmware's CPU a chase through more than a few tens of KiB
  // evicts the firmware's own cache lines every cycle (its median doubled with 2 MiB).
  app.add_option("--floor-mem-kib", o.floor_mem_kib,
                 "memory-floor kernels (MemoryFloor, compute_floor.h) of --floor-us each, over these working "
                 "sets (KiB; they share the firmware's caches: use a separate run)")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--json", o.json_path, "write the figures as JSON to this file");
  app.add_option("--cycles-csv", o.cycles_csv, "write every cycle's timings (ns) to this CSV file");
  app.add_option(
         "--stand", o.stand_kind,
         "stand controller: core (estimator + standing policies + low level) or posture (joint PD adapter)")
      ->check(CLI::IsMember({"core", "posture"}));
}

// The robot behind the firmware's buses: the simulator's session on one end of
// in-process bus pairs, or the fake nodes (which own their buses).
struct Robot {
  std::unique_ptr<stride::drivers::InProcessBusPairs> pairs;
  std::unique_ptr<stride::simhost::SimSession> session;
  std::unique_ptr<fw::fake::FakeNodes> fake;
  std::vector<stride::drivers::CanBus*> firmware_buses;
};

// Builds the robot; adjusts `cfg` to what it needs. False (with `err`) when the scenario is refused.
bool make_robot(const Options& o, fw::FirmwareConfig& cfg, Robot& r, std::string& err) {
  if (o.robot == "sim") {
    stride::simhost::Scenario sc;
    const std::string text =
        "{\"name\": \"jitter-stand\", \"duration_s\": " + std::to_string(o.duration_s + 10.0) + "}";
    if (!stride::simhost::parse_scenario(text, "stride-jitter", sc, &err)) return false;
    r.pairs = std::make_unique<stride::drivers::InProcessBusPairs>();
    for (const fw::BusConfig& b : cfg.buses) r.pairs->add(b.name, "firmware", "robot");
    r.session = std::make_unique<stride::simhost::SimSession>(sc, stride::drivers::default_bus_map(),
                                                              r.pairs->robot());
    r.firmware_buses = r.pairs->master();
    // simhost's nodes beat only while the world advances (not on the hoist): accept the boot-up heartbeat.
    cfg.limits.heartbeat_timeout_ns = 60'000'000'000;
  } else {
    r.fake = std::make_unique<fw::fake::FakeNodes>(cfg);
    r.firmware_buses = r.fake->firmware_buses();
    // A standing posture (bent knees) so that the core chain has a well-posed robot to work on.
    for (int s = 0; s < 2; ++s) {
      r.fake->q_raw[s * 4 + 1] = -0.25;
      r.fake->q_raw[s * 4 + 3] = 0.5;
    }
  }
  return true;
}

// The robot's side of the run, on its own thread one priority below the
// firmware's, until `done`; with --walk it sends start walking once standing.
void run_robot(const Options& o, const fw::FirmwareConfig& cfg, Robot& robot, fw::FirmwareStack& stack,
               const std::atomic<bool>& done) {
  // At one priority below the firmware (a real-time simulator would), so that the in-process
  // hub's mutex is never held by a preempted SCHED_OTHER thread.
  fw::RtConfig rc = cfg.rt;
  rc.priority = cfg.rt.priority > 1 ? cfg.rt.priority - 1 : 1;
  rc.cpu = cfg.rt.cpu == 0 ? 1 : (cfg.rt.cpu > 0 ? 0 : -1);  // the other CPU of this 2-core machine
  rc.stack_prefault_bytes = 0;
  fw::RtSetupReport ignored;
  fw::setup_rt_thread(rc, ignored);
  auto start_walking_once_standing = [&] {
    if (o.walk && stack.status().read().mode == fw::Mode::kStand)
      (void)stack.command(fw::CommandKind::kStartWalking);
  };
  if (robot.session) {
    // The simulator polls its buses on its own 250 us clock instead of waiting on them:
    // a waiting reader makes every firmware write wake it (a futex wake and an
    // inter-processor interrupt, ~20 us of the firmware's cycle on this VM), which no
    // robot's drives cost the firmware (on the robot the drives are across the wire).
    const std::int64_t t0 = fw::monotonic_ns();
    constexpr std::int64_t kPollNs = 250'000;
    std::int64_t next = t0;
    while (!done.load()) {
      next += kPollNs;
      const timespec ts = fw::to_timespec(next);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      robot.session->poll();
      robot.session->advance_to(static_cast<double>(fw::monotonic_ns() - t0) * 1e-9);
      start_walking_once_standing();
    }
    return;
  }
  while (!done.load()) {
    (void)robot.fake->robot_bus(0).wait_readable(2'000'000);
    robot.fake->step();
    start_walking_once_standing();
  }
}

// The compute floor (compute_floor.h): fixed ALU kernels of 0.5x, 1x and 2x
// --floor-us, run back to back by a thread on the firmware's CPU and priority,
// half a period after each firmware cycle, for the whole run: the machine's
// compute-time tail for work of that size, beside the firmware, in the same run.
// Memory floors: the same slot, --floor-us each, over working sets like a controller's.
struct Floors {
  static constexpr int kSizes = 3;
  static constexpr double kScale[kSizes] = {0.5, 1.0, 2.0};
  std::vector<std::int32_t> ns[kSizes];
  fw::ComputeFloor kernel[kSizes];
  std::vector<std::unique_ptr<fw::MemoryFloor>> mem_kernel;
  std::vector<std::vector<std::int32_t>> mem_ns;
  std::thread thread;

  void start(const Options& o, const fw::FirmwareConfig& cfg, std::uint64_t n_cycles,
             const std::atomic<std::int64_t>& rt_start_ns, const std::atomic<bool>& done) {
    if (o.floor_us <= 0) return;
    for (int kib : o.floor_mem_kib) {
      mem_kernel.push_back(std::make_unique<fw::MemoryFloor>(static_cast<std::size_t>(kib) * 1024));
      mem_ns.emplace_back();
      mem_ns.back().reserve(n_cycles + 16);
    }
    for (auto& v : ns) v.reserve(n_cycles + 16);
    thread = std::thread([this, &o, &cfg, n_cycles, &rt_start_ns, &done] {
      fw::RtConfig rc = cfg.rt;
      rc.stack_prefault_bytes = 0;
      fw::RtSetupReport ignored;
      fw::setup_rt_thread(rc, ignored);
      for (int k = 0; k < kSizes; ++k)
        kernel[k].calibrate(static_cast<std::int64_t>(o.floor_us * 1e3 * kScale[k]));
      for (auto& m : mem_kernel) m->calibrate(static_cast<std::int64_t>(o.floor_us * 1e3));
      std::int64_t t0 = 0;
      while ((t0 = rt_start_ns.load()) == 0 && !done.load())
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      for (std::uint64_t c = 1; c <= n_cycles && !done.load(); ++c) {
        const std::int64_t at = t0 + static_cast<std::int64_t>(c) * cfg.period_ns + cfg.period_ns / 2;
        const timespec ts = fw::to_timespec(at);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        for (int k = 0; k < kSizes; ++k)
          ns[k].push_back(static_cast<std::int32_t>(kernel[k].timed_run_ns(static_cast<double>(c))));
        for (std::size_t k = 0; k < mem_kernel.size(); ++k)
          mem_ns[k].push_back(
              static_cast<std::int32_t>(std::min<std::int64_t>(mem_kernel[k]->timed_run_ns(), INT32_MAX)));
      }
    });
  }
  void join() {
    if (thread.joinable()) thread.join();
  }
};

// --busy-poll: a SCHED_IDLE spinner on the RT CPU whenever the RT thread sleeps; the RT thread preempts it.
std::thread start_spinner(const fw::FirmwareConfig& cfg, const std::atomic<bool>& spin_done) {
  return std::thread([&cfg, &spin_done] {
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

// The walk controller alone in real time: the recorded walk fed to a fresh walk
// controller at the same period, priority and CPU, with the simulator stopped.
// Against the "walk controller" row: what the real-time simulator on the other
// core (and the rest of the test rig) adds to the controller's time.
struct ReplayTiming {
  std::vector<std::int32_t> ns;
  std::size_t mismatches = 0;
};
ReplayTiming replay_in_real_time(const fw::WalkRecorder& rec, const fw::FirmwareConfig& cfg) {
  ReplayTiming out;
  out.ns.reserve(rec.steps.size());
  std::thread replay_thread([&] {
    fw::RtSetupReport ignored;
    fw::setup_rt_thread(cfg.rt, ignored);
    std::int64_t next = fw::monotonic_ns();
    const fw::ReplayResult rr = fw::replay_walk(
        rec, cfg.walk, 1,
        [&](int, std::size_t, const std::function<void()>& run_warm, const std::function<void()>& run_step) {
          next += cfg.period_ns;
          // The same wait and warm-up as the loop's (rt.warm_lead_us).
          std::int64_t t0 = 0;
          (void)fw::wait_for_period(next, static_cast<std::int64_t>(cfg.rt.warm_lead_us) * 1000, run_warm,
                                    &t0);
          run_step();
          out.ns.push_back(
              static_cast<std::int32_t>(std::min<std::int64_t>(fw::monotonic_ns() - t0, INT32_MAX)));
        });
    out.mismatches = rr.ok ? rr.mismatches : rec.steps.size();
  });
  replay_thread.join();
  return out;
}

// What the run measured, for the report.
struct Measured {
  fw::LoopStats stats;
  fw::Percentiles lat, comp, rd, wr;
  CyclictestResult ct;
  ReplayTiming replay;
  fw::Percentiles floor_p[Floors::kSizes];
  std::vector<fw::Percentiles> mem_p;
  double ratio = NAN;
};

void print_row(const char* label, const fw::Percentiles& p, double scale, const std::string& tail = "") {
  std::printf("  %-28s %9.1f %9.1f %9.1f %9.1f%s\n", label, p.p50 * scale, p.p99 * scale, p.p999 * scale,
              p.max * scale, tail.c_str());
}

void print_walk_rows(const TimedController& timed_walk) {
  if (timed_walk.step_ns().empty()) return;
  const fw::Percentiles ws = fw::percentiles(timed_walk.step_ns());
  print_row("  of which walk controller", ws, 1e-3, "   (" + std::to_string(ws.n) + " walk cycles)");
  // The same steps split by phase change (the lift-off cycle runs the coordinator twice).
  std::vector<std::int32_t> changed, steady;
  for (std::size_t i = 0; i < timed_walk.step_ns().size(); ++i)
    (timed_walk.phase_change()[i] ? changed : steady).push_back(timed_walk.step_ns()[i]);
  if (changed.empty()) return;
  const fw::Percentiles pc = fw::percentiles(changed), ps = fw::percentiles(steady);
  print_row("    walk, phase unchanged", ps, 1e-3, "   (" + std::to_string(ps.n) + " cycles)");
  print_row("    walk, phase changes", pc, 1e-3,
            "   (" + std::to_string(pc.n) + " lift-off/touchdown cycles)");
}

void print_report(const Options& o, const fw::FirmwareConfig& cfg, const fw::RtSetupReport& rt,
                  fw::FirmwareStack& stack, const TimedController& timed_walk, Measured& r) {
  const int period_us = static_cast<int>(cfg.period_ns / 1000);
  const fw::FirmwareCycle& cycle = stack.cycle();
  const auto& trip = cycle.supervisor().last_trip();
  std::printf(
      "stride-jitter: %.1f s at %d us period, SCHED_FIFO %d, CPU %d%s%s, robot=%s (in-process CAN)\n"
      "  stand controller: %s\n",
      o.duration_s, period_us, cfg.rt.priority, cfg.rt.cpu, rt.degraded() ? " (DEGRADED RT)" : "",
      std::string(o.busy_poll ? ", busy-poll" : "")
          .append(cfg.rt.warm_lead_us > 0 ? ", cache warm-up" : "")
          .c_str(),
      o.robot.c_str(), stack.stand().name());
  std::printf("  final mode %s%s%s; %llu cycles, %llu overruns (max %u in a row), %llu missed periods\n",
              fw::to_string(cycle.mode()), trip.verdict.tripped() ? ", trip: " : "",
              trip.verdict.tripped() ? stride::core::supervisor::to_string(trip.verdict.reason) : "",
              static_cast<unsigned long long>(r.stats.cycles),
              static_cast<unsigned long long>(r.stats.overruns), r.stats.max_consecutive_overruns,
              static_cast<unsigned long long>(r.stats.missed_periods));
  std::printf("  %-28s %9s %9s %9s %9s\n", "", "p50 us", "p99 us", "p99.9 us", "max us");
  print_row("firmware wake-up latency", r.lat, 1e-3);
  print_row("firmware cycle compute", r.comp, 1e-3);
  print_row("  of which bus read+decode", r.rd, 1e-3);
  print_row("  of which encode+bus write", r.wr, 1e-3);
  print_walk_rows(timed_walk);
  if (!r.replay.ns.empty()) {
    const fw::Percentiles rp = fw::percentiles(r.replay.ns);
    print_row("  walk, RT replay, no sim", rp, 1e-3,
              "   (" + std::to_string(rp.n) + " steps, " +
                  (r.replay.mismatches == 0 ? "identical" : "MISMATCHED") + " torques)");
  }
  if (o.floor_us > 0) {
    for (int k = 0; k < Floors::kSizes; ++k)
      print_row(("compute floor, " + std::to_string(static_cast<int>(o.floor_us * Floors::kScale[k])) +
                 " us kernel")
                    .c_str(),
                r.floor_p[k], 1e-3);
  }
  for (std::size_t k = 0; k < r.mem_p.size(); ++k)
    print_row(("memory floor, " + std::to_string(o.floor_mem_kib[k]) + " KiB").c_str(), r.mem_p[k], 1e-3);
  if (o.no_cyclictest) return;
  if (!r.ct.ok) {
    std::printf("  cyclictest: %s\n", r.ct.error.c_str());
    return;
  }
  print_row("cyclictest latency", r.ct.latency_us, 1.0, "   (" + std::to_string(r.ct.samples) + " samples)");
  std::printf(
      "  p99.9 latency ratio firmware/cyclictest: %.2f (target <= 1.25); compute p99.9 %.1f us (target <= "
      "60)\n",
      r.ratio, r.comp.p999 * 1e-3);
}

// One row per cycle: wake-up latency, compute and bus phases (ns), and, for the
// walk cycles, the walk controller's step and its phase-change flag.
void write_cycles_csv(const std::string& path, const fw::TimingRecorder& rec, const TimedRobotIo& timed_io,
                      const TimedController& timed_walk) {
  std::ofstream f(path);
  f << "cycle,latency_ns,compute_ns,read_ns,write_ns,walk_step_ns,phase_change\n";
  const auto& lv = rec.latency_ns();
  const auto& cv = rec.compute_ns();
  std::vector<std::int32_t> walk_at(lv.size(), -1);
  for (std::size_t k = 0; k < timed_walk.cycle().size(); ++k) {
    const std::int32_t c = timed_walk.cycle()[k];
    if (c >= 0 && static_cast<std::size_t>(c) < walk_at.size())
      walk_at[static_cast<std::size_t>(c)] = static_cast<std::int32_t>(k);
  }
  auto at = [](const std::vector<std::int32_t>& v, std::size_t i) { return i < v.size() ? v[i] : -1; };
  for (std::size_t i = 0; i < lv.size(); ++i) {
    f << i << ',' << lv[i] << ',' << cv[i] << ',' << at(timed_io.read_ns(), i) << ','
      << at(timed_io.write_ns(), i) << ',';
    if (walk_at[i] >= 0) {
      const auto k = static_cast<std::size_t>(walk_at[i]);
      f << timed_walk.step_ns()[k] << ',' << static_cast<int>(timed_walk.phase_change()[k]) << '\n';
    } else {
      f << ",\n";
    }
  }
}

void write_json(const Options& o, const fw::FirmwareConfig& cfg, const fw::RtSetupReport& rt,
                fw::FirmwareStack& stack, const Measured& r) {
  auto pct_json = [](const fw::Percentiles& p, double scale) {
    std::ostringstream s;
    s << "{\"p50\": " << p.p50 * scale << ", \"p99\": " << p.p99 * scale << ", \"p999\": " << p.p999 * scale
      << ", \"max\": " << p.max * scale << "}";
    return s.str();
  };
  std::ofstream j(o.json_path);
  j << "{\n  \"duration_s\": " << o.duration_s << ",\n  \"period_us\": " << cfg.period_ns / 1000
    << ",\n  \"priority\": " << cfg.rt.priority << ",\n  \"cpu\": " << cfg.rt.cpu
    << ",\n  \"degraded_rt\": " << (rt.degraded() ? "true" : "false") << ",\n  \"robot\": \"" << o.robot
    << "\",\n  \"stand_controller\": \"" << stack.stand().name() << "\",\n  \"cycles\": " << r.stats.cycles
    << ",\n  \"overruns\": " << r.stats.overruns << ",\n  \"final_mode\": \""
    << fw::to_string(stack.cycle().mode()) << "\",\n  \"wake_latency_us\": " << pct_json(r.lat, 1e-3)
    << ",\n  \"compute_us\": " << pct_json(r.comp, 1e-3);
  if (r.ct.ok)
    j << ",\n  \"cyclictest_latency_us\": " << pct_json(r.ct.latency_us, 1.0)
      << ",\n  \"p999_ratio\": " << r.ratio;
  if (o.floor_us > 0) {
    j << ",\n  \"compute_floor_us\": [";
    for (int k = 0; k < Floors::kSizes; ++k) {
      const std::string p = pct_json(r.floor_p[k], 1e-3);
      j << (k ? ", " : "") << "{\"kernel_us\": " << o.floor_us * Floors::kScale[k] << ", " << p.substr(1);
    }
    j << "]";
    j << ",\n  \"memory_floor_us\": [";
    for (std::size_t k = 0; k < r.mem_p.size(); ++k) {
      const std::string p = pct_json(r.mem_p[k], 1e-3);
      j << (k ? ", " : "") << "{\"working_set_kib\": " << o.floor_mem_kib[k] << ", " << p.substr(1);
    }
    j << "]";
  }
  j << "\n}\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-jitter: firmware loop timing against a robot on CAN, beside cyclictest"};
  Options o;
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);

  auto loaded = fw::load_config(o.config_path);
  if (!loaded.config) {
    std::fprintf(stderr, "stride-jitter: %s\n", loaded.error.message().c_str());
    return 2;
  }
  fw::FirmwareConfig cfg = *loaded.config;
  for (auto& b : cfg.buses) b.kind = fw::BusKind::kInProcess;
  if (o.priority > 0) cfg.rt.priority = o.priority;
  if (o.cpu != -2) cfg.rt.cpu = o.cpu;
  if (o.warm_lead_us >= 0) cfg.rt.warm_lead_us = static_cast<std::uint32_t>(o.warm_lead_us);
  const std::uint64_t n_cycles =
      static_cast<std::uint64_t>(o.duration_s * 1e9 / static_cast<double>(cfg.period_ns));

  fw::RtSetupReport rt;
  fw::setup_rt_process(cfg.rt, rt);

  Robot robot;
  std::string err;
  if (!make_robot(o, cfg, robot, err)) {
    std::fprintf(stderr, "stride-jitter: %s\n", err.c_str());
    return 2;
  }

  // The firmware, its bus phases and walk steps timed; with --walk the walk is
  // recorded for the replay (reserved: no allocation in the RT thread).
  fw::Logger logger(cfg.log_ring_records);
  if (!logger.start("", err)) return 4;
  std::unique_ptr<TimedRobotIo> timed_io;
  std::unique_ptr<fw::WalkRecorder> walk_recorder;
  std::unique_ptr<TimedController> timed_walk;
  fw::FirmwareStack stack;
  fw::StackOptions opt;
  opt.stand = o.stand_kind == "posture" ? fw::StandKind::kPosture : fw::StandKind::kPolicy;
  opt.log = &logger;
  opt.wrap_io = [&](fw::RobotIo& io) {
    timed_io = std::make_unique<TimedRobotIo>(io, n_cycles + 16);
    return timed_io.get();
  };
  opt.wrap_walk = [&](fw::ModeController& walk) {
    fw::ModeController* inner = &walk;
    if (o.walk && !o.no_replay) {
      walk_recorder = std::make_unique<fw::WalkRecorder>(walk, n_cycles + 16);
      inner = walk_recorder.get();
    }
    timed_walk = std::make_unique<TimedController>(*inner, n_cycles + 16, &stack.walk().telemetry(),
                                                   &timed_io->read_ns());
    return timed_walk.get();
  };
  if (stack.configure(cfg, robot.firmware_buses, opt) != stride::core::Status::kOk) {
    std::fprintf(stderr, "stride-jitter: %s\n", stack.error().c_str());
    return 3;
  }
  if (o.walk) std::fprintf(stderr, "stride-jitter: walk controller: %s\n", stack.walk_in_cycle().name());

  std::atomic<bool> stop{false}, done{false}, spin_done{false};
  std::atomic<std::int64_t> rt_start_ns{0};
  std::thread robot_thread([&] { run_robot(o, cfg, robot, stack, done); });
  Floors floors;
  floors.start(o, cfg, n_cycles, rt_start_ns, done);
  std::thread spinner;
  if (o.busy_poll) spinner = start_spinner(cfg, spin_done);

  fw::TimingRecorder rec(n_cycles + 16);
  Measured r;
  std::thread rt_thread([&] {
    fw::setup_rt_thread(cfg.rt, rt);
    if (stack.activate(fw::monotonic_ns()) != stride::core::Status::kOk)
      std::fprintf(stderr, "stride-jitter: warning: %s\n", stack.error().c_str());
    rt_start_ns.store(fw::monotonic_ns());
    r.stats = fw::run_realtime(stack.cycle(), cfg.period_ns, stop, n_cycles, &rec, rt.degraded(),
                               static_cast<std::int64_t>(cfg.rt.warm_lead_us) * 1000);
    stack.cycle().deactivate(fw::monotonic_ns());
  });
  rt_thread.join();
  done.store(true);
  robot_thread.join();
  floors.join();
  logger.stop();
  for (const auto& w : rt.warnings) std::fprintf(stderr, "stride-jitter: warning: %s\n", w.c_str());

  r.lat = fw::percentiles(rec.latency_ns());
  r.comp = fw::percentiles(rec.compute_ns());
  r.rd = fw::percentiles(timed_io->read_ns());
  r.wr = fw::percentiles(timed_io->write_ns());
  if (walk_recorder && !walk_recorder->steps.empty()) r.replay = replay_in_real_time(*walk_recorder, cfg);
  if (!o.no_cyclictest) {
    r.ct = run_cyclictest(static_cast<int>(cfg.period_ns / 1000), cfg.rt.priority, cfg.rt.cpu, o.duration_s);
    if (r.ct.ok) r.ratio = r.ct.latency_us.p999 > 0 ? (r.lat.p999 * 1e-3) / r.ct.latency_us.p999 : NAN;
  }
  spin_done.store(true);
  if (spinner.joinable()) spinner.join();
  if (o.floor_us > 0)
    for (int k = 0; k < Floors::kSizes; ++k) r.floor_p[k] = fw::percentiles(floors.ns[k]);
  for (const auto& v : floors.mem_ns) r.mem_p.push_back(fw::percentiles(v));

  print_report(o, cfg, rt, stack, *timed_walk, r);
  if (!o.cycles_csv.empty()) write_cycles_csv(o.cycles_csv, rec, *timed_io, *timed_walk);
  if (!o.json_path.empty()) write_json(o, cfg, rt, stack, r);
  return 0;
}
