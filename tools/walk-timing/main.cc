// stride-walk-timing: the firmware cycle's compute time while the Simbody robot
// walks (firmware <-> in-process CAN <-> simhost, lockstep, one thread), per
// cycle, as thread CPU time and wall time, split by firmware mode. The CPU
// figures do not count time the thread spent preempted, so on a shared machine
// they are the steadier measure of the code's cost; the wall figures include
// the machine's noise. The simulator's work is outside the measured span.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "runner.h"

#include "stride/firmware/compute_floor.h"
#include "stride/firmware/config.h"
#include "stride/firmware/core_tables.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

double now_s(clockid_t c) {
  timespec t{};
  clock_gettime(c, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Times each cycle; from cycle kCalibrateAt on, also runs the compute floor
// (firmware/compute_floor.h: a fixed ALU kernel calibrated to the median of the
// cycles so far) right after each cycle, timed the same way: the machine's tail
// for work of the firmware's median, in the same run and thread.
class Timer final : public ex::CycleObserver {
 public:
  static constexpr std::size_t kCalibrateAt = 1000;
  void begin() override {
    cpu0_ = now_s(CLOCK_THREAD_CPUTIME_ID);
    wall0_ = now_s(CLOCK_MONOTONIC);
  }
  void end() override {
    cpu_us.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - cpu0_));
    wall_us.push_back(1e6 * (now_s(CLOCK_MONOTONIC) - wall0_));
    if (!with_floor) return;
    if (cpu_us.size() == kCalibrateAt) {
      std::vector<double> recent(cpu_us.end() - kCalibrateAt / 2, cpu_us.end());
      std::nth_element(recent.begin(), recent.begin() + static_cast<std::ptrdiff_t>(recent.size() / 2), recent.end());
      floor_target_us = recent[recent.size() / 2];
      floor.calibrate(static_cast<std::int64_t>(floor_target_us * 1e3));
    } else if (cpu_us.size() > kCalibrateAt) {
      const double c0 = now_s(CLOCK_THREAD_CPUTIME_ID), w0 = now_s(CLOCK_MONOTONIC);
      floor.run(static_cast<double>(cpu_us.size()));
      floor_cpu_us.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - c0));
      floor_wall_us.push_back(1e6 * (now_s(CLOCK_MONOTONIC) - w0));
    }
  }
  bool with_floor = true;
  std::vector<double> cpu_us, wall_us, floor_cpu_us, floor_wall_us;
  double floor_target_us = 0;
  stride::firmware::ComputeFloor floor;

 private:
  double cpu0_ = 0, wall0_ = 0;
};

// Records what walk mode's controller is fed (the context of enter() and of every
// step, with a copy of the measurements) and the torques it returns, for the replay.
class WalkRecorder final : public stride::firmware::ModeController {
 public:
  struct Step {
    stride::firmware::Measurements m;
    stride::firmware::ControlContext ctx;
    stride::firmware::Torques tau;
    stride::core::Status status;
  };
  explicit WalkRecorder(stride::firmware::ModeController& inner) : inner_(inner) {}
  [[nodiscard]] const char* name() const noexcept override { return inner_.name(); }
  [[nodiscard]] bool is_adapter() const noexcept override { return inner_.is_adapter(); }
  void enter(const stride::firmware::ControlContext& ctx, const stride::firmware::Torques& tau_last) noexcept override {
    if (!entered_) {  // the first walk entry only: the replay starts from it
      entered_ = true;
      enter_m_ = *ctx.m;
      enter_ctx_ = ctx;
      enter_tau_ = tau_last;
    }
    inner_.enter(ctx, tau_last);
  }
  [[nodiscard]] stride::core::Status step(const stride::firmware::ControlContext& ctx,
                                          stride::firmware::Torques& tau_out) noexcept override {
    const stride::core::Status st = inner_.step(ctx, tau_out);
    if (entered_ && !left_) steps.push_back(Step{*ctx.m, ctx, tau_out, st});
    return st;
  }
  void request_stop() noexcept override {
    left_ = true;  // the replay covers the walk up to the first stop request
    inner_.request_stop();
  }
  [[nodiscard]] bool stopped() const noexcept override { return inner_.stopped(); }

  std::vector<Step> steps;
  bool entered_ = false, left_ = false;
  stride::firmware::Measurements enter_m_{};
  stride::firmware::ControlContext enter_ctx_{};
  stride::firmware::Torques enter_tau_{};

 private:
  stride::firmware::ModeController& inner_;
};

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// The walk controller alone, back to back: a fresh controller (same tables,
// same configuration) is fed the recorded contexts, `passes` times. It must give
// the recorded torques bit for bit (the controller is deterministic); its time
// per step is then the code's own cost with the caches and the CPU to itself
// (no simulator between the cycles), beside a floor kernel at its median.
void replay(const WalkRecorder& rec, const std::string& config_path, int passes, bool with_floor) {
  namespace fw = stride::firmware;
  auto loaded = fw::load_config(config_path);
  if (!loaded.config) {
    std::fprintf(stderr, "stride-walk-timing: replay: %s\n", loaded.error.message().c_str());
    return;
  }
  auto tables = std::make_unique<fw::CoreTables>();
  fw::load_core_tables(*tables);
  if (!tables->walking_ready) {
    std::fprintf(stderr, "stride-walk-timing: replay: the walking tables did not build\n");
    return;
  }
  std::vector<double> cpu, floor_cpu;
  std::size_t mismatches = 0;
  fw::ComputeFloor floor;
  for (int pass = 0; pass < passes; ++pass) {
    fw::CoreWalkController walk(&tables->coordinator, loaded.config->walk);
    fw::ControlContext ctx = rec.enter_ctx_;
    ctx.m = &rec.enter_m_;
    walk.enter(ctx, rec.enter_tau_);
    for (const auto& s : rec.steps) {
      ctx = s.ctx;
      ctx.m = &s.m;
      fw::Torques tau{};
      const double c0 = now_s(CLOCK_THREAD_CPUTIME_ID);
      const stride::core::Status st = walk.step(ctx, tau);
      cpu.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - c0));
      if (st != s.status || std::memcmp(tau.data(), s.tau.data(), sizeof(tau)) != 0) ++mismatches;
      if (with_floor && pass > 0) {  // calibrated after the first pass, to that pass's median
        const double f0 = now_s(CLOCK_THREAD_CPUTIME_ID);
        floor.run(static_cast<double>(cpu.size()));
        floor_cpu.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - f0));
      }
    }
    if (with_floor && pass == 0) floor.calibrate(static_cast<std::int64_t>(pct(cpu, 50) * 1e3));
  }
  std::printf("  replay: the recorded walk (%zu steps) through a fresh walk controller, %d passes back to back:\n"
              "  %s torques (bitwise, every step of every pass)\n",
              rec.steps.size(), passes, mismatches == 0 ? "identical" : "MISMATCHED");
  if (mismatches != 0) std::printf("  (%zu steps differ)\n", mismatches);
  std::printf("  walk step CPU      %9.1f %9.1f %9.1f %9.1f\n", pct(cpu, 50), pct(cpu, 99), pct(cpu, 99.9), pct(cpu, 100));
  if (!floor_cpu.empty())
    std::printf("  compute floor CPU  %9.1f %9.1f %9.1f %9.1f  (calibrated to the first pass's median)\n",
                pct(floor_cpu, 50), pct(floor_cpu, 99), pct(floor_cpu, 99.9), pct(floor_cpu, 100));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-walk-timing: firmware cycle compute time while the simulated robot walks"};
  std::string scenario_path = std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/demo_walk.json";
  double duration_s = 20.0;
  app.add_option("-s,--scenario", scenario_path, "scenario JSON (default: the walking demo)");
  app.add_option("-d,--duration", duration_s, "simulated seconds");
  std::string config_path = STRIDE_FW_DEFAULT_CONFIG;
  app.add_option("-c,--config", config_path, "firmware configuration (its walk section applies)");
  bool no_floor = false;
  app.add_flag("--no-floor", no_floor, "do not run the compute-floor kernel after each cycle");
  int replays = 3;
  app.add_option("--replays", replays,
                 "then replay the recorded walk this many times back to back through a fresh walk controller (0: none)");
  CLI11_PARSE(app, argc, argv);
  sh::Scenario sc;
  std::string err;
  if (!sh::loadScenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-walk-timing: %s\n", err.c_str());
    return 2;
  }
  sc.duration_s = duration_s;
  Timer timer;
  timer.with_floor = !no_floor;
  ex::RunOptions opt;
  opt.firmware_config = config_path;
  opt.trace_every = 1;
  opt.observer = &timer;
  std::unique_ptr<WalkRecorder> recorder;
  opt.wrap_walk = [&](stride::firmware::ModeController& inner) -> stride::firmware::ModeController* {
    recorder = std::make_unique<WalkRecorder>(inner);
    recorder->steps.reserve(static_cast<std::size_t>(duration_s * 400.0) + 16);
    return recorder.get();
  };
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    std::fprintf(stderr, "stride-walk-timing: %s\n", err.c_str());
    return 3;
  }
  // Trace rows are written after each cycle once released from the hoist; the
  // cycles before release are the first ones. Keep the walk-mode cycles.
  const std::size_t n = timer.cpu_us.size(), rows = r.trace.size();
  std::vector<double> cpu, wall, cpu_single, cpu_double, cpu_transition;
  for (std::size_t i = 0; i < rows && i < n; ++i) {
    if (r.trace[i].mode != 3) continue;  // firmware::Mode::kWalk
    const double c = timer.cpu_us[n - rows + i];
    cpu.push_back(c);
    wall.push_back(timer.wall_us[n - rows + i]);
    // A cycle whose phase differs from the previous one's is a lift-off or touchdown
    // cycle: the walk controller runs the coordinator a second time in it.
    const bool transition = i > 0 && r.trace[i - 1].mode == 3 && r.trace[i - 1].walk_phase != r.trace[i].walk_phase;
    if (transition) cpu_transition.push_back(c);
    else (r.trace[i].walk_phase == 0 ? cpu_single : cpu_double).push_back(c);
  }
  std::printf("stride-walk-timing: %zu walk-mode cycles of %zu (%s, fell=%d, final mode %s)\n", cpu.size(), n,
              sc.name.c_str(), r.sim.fell ? 1 : 0, r.final_mode.c_str());
  std::printf("                        p50 us    p99 us  p99.9 us    max us\n");
  std::printf("  cycle compute CPU  %9.1f %9.1f %9.1f %9.1f\n", pct(cpu, 50), pct(cpu, 99), pct(cpu, 99.9),
              pct(cpu, 100));
  std::printf("  cycle compute wall %9.1f %9.1f %9.1f %9.1f\n", pct(wall, 50), pct(wall, 99), pct(wall, 99.9),
              pct(wall, 100));
  std::printf("  CPU, single support %9.1f %9.1f %9.1f %9.1f  (%zu cycles)\n", pct(cpu_single, 50),
              pct(cpu_single, 99), pct(cpu_single, 99.9), pct(cpu_single, 100), cpu_single.size());
  std::printf("  CPU, double support %9.1f %9.1f %9.1f %9.1f  (%zu cycles)\n", pct(cpu_double, 50),
              pct(cpu_double, 99), pct(cpu_double, 99.9), pct(cpu_double, 100), cpu_double.size());
  std::printf("  CPU, phase changes %9.1f %9.1f %9.1f %9.1f  (%zu lift-off/touchdown cycles: two coordinator passes)\n",
              pct(cpu_transition, 50), pct(cpu_transition, 99), pct(cpu_transition, 99.9), pct(cpu_transition, 100),
              cpu_transition.size());
  if (!timer.floor_cpu_us.empty()) {
    const auto& f = timer.floor_cpu_us;
    std::printf("  compute floor CPU  %9.1f %9.1f %9.1f %9.1f  (fixed ALU kernel calibrated to %.1f us, run after each\n"
                "                                                        cycle from cycle %zu: %zu samples; compute_floor.h)\n",
                pct(f, 50), pct(f, 99), pct(f, 99.9), pct(f, 100), timer.floor_target_us, Timer::kCalibrateAt,
                f.size());
    const auto& fw_ = timer.floor_wall_us;
    std::printf("  compute floor wall %9.1f %9.1f %9.1f %9.1f\n", pct(fw_, 50), pct(fw_, 99), pct(fw_, 99.9), pct(fw_, 100));
  }
  if (replays > 0 && recorder && !recorder->steps.empty()) replay(*recorder, config_path, replays, !no_floor);
  return r.sim.fell ? 1 : 0;
}
