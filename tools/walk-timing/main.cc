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
#include "stride/firmware/testing/compute_floor.h"
#include "stride/firmware/testing/walk_replay.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

double now_s(clockid_t c) {
  timespec t{};
  clock_gettime(c, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Times each cycle; from cycle kCalibrateAt on, also runs the compute floor
// (compute_floor.h: a fixed ALU kernel calibrated to the median of the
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
      std::nth_element(recent.begin(), recent.begin() + static_cast<std::ptrdiff_t>(recent.size() / 2),
                       recent.end());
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

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// The replay (walk_replay.h) timed: thread CPU time per step, and from the
// second pass on a floor kernel calibrated to the first pass's median after each.
void timed_replay(const stride::firmware::WalkRecorder& rec, const std::string& config_path, int passes,
                  bool with_floor) {
  std::vector<double> cpu, floor_cpu;
  stride::firmware::ComputeFloor floor;
  int calibrated_pass = -1;
  const stride::firmware::ReplayResult r = stride::firmware::replay_walk(
      rec, config_path, passes,
      [&](int pass, std::size_t, const std::function<void()>&, const std::function<void()>& step) {
        if (with_floor && pass == 1 && calibrated_pass < 0) {
          floor.calibrate(static_cast<std::int64_t>(pct(cpu, 50) * 1e3));
          calibrated_pass = pass;
        }
        const double c0 = now_s(CLOCK_THREAD_CPUTIME_ID);
        step();
        cpu.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - c0));
        if (calibrated_pass >= 0) {
          const double f0 = now_s(CLOCK_THREAD_CPUTIME_ID);
          floor.run(static_cast<double>(cpu.size()));
          floor_cpu.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - f0));
        }
      });
  if (!r.ok) {
    std::fprintf(stderr, "stride-walk-timing: replay: %s\n", r.error.c_str());
    return;
  }
  std::printf(
      "  replay: the recorded walk (%zu steps) through a fresh walk controller, %d passes back to back:\n"
      "  %s torques (bitwise, every step of every pass)\n",
      rec.steps.size(), passes, r.mismatches == 0 ? "identical" : "MISMATCHED");
  if (r.mismatches != 0) std::printf("  (%zu steps differ)\n", r.mismatches);
  std::printf("  walk step CPU      %9.1f %9.1f %9.1f %9.1f\n", pct(cpu, 50), pct(cpu, 99), pct(cpu, 99.9),
              pct(cpu, 100));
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
  app.add_option(
      "--replays", replays,
      "then replay the recorded walk this many times back to back through a fresh walk controller (0: none)");
  CLI11_PARSE(app, argc, argv);
  sh::Scenario sc;
  std::string err;
  if (!sh::load_scenario(scenario_path, sc, &err)) {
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
  std::unique_ptr<stride::firmware::WalkRecorder> recorder;
  opt.wrap_walk = [&](stride::firmware::ModeController& inner) -> stride::firmware::ModeController* {
    recorder = std::make_unique<stride::firmware::WalkRecorder>(
        inner, static_cast<std::size_t>(duration_s * 400.0) + 16);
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
    // cycle (a lift-off cycle runs the coordinator a second time, in the new phase).
    const bool transition =
        i > 0 && r.trace[i - 1].mode == 3 && r.trace[i - 1].walk_phase != r.trace[i].walk_phase;
    if (transition)
      cpu_transition.push_back(c);
    else
      (r.trace[i].walk_phase == 0 ? cpu_single : cpu_double).push_back(c);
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
  std::printf(
      "  CPU, phase changes %9.1f %9.1f %9.1f %9.1f  (%zu lift-off/touchdown cycles; a lift-off runs the "
      "coordinator twice)\n",
      pct(cpu_transition, 50), pct(cpu_transition, 99), pct(cpu_transition, 99.9), pct(cpu_transition, 100),
      cpu_transition.size());
  if (!timer.floor_cpu_us.empty()) {
    const auto& f = timer.floor_cpu_us;
    std::printf(
        "  compute floor CPU  %9.1f %9.1f %9.1f %9.1f  (fixed ALU kernel calibrated to %.1f us, run after "
        "each\n"
        "                                                        cycle from cycle %zu: %zu samples; "
        "compute_floor.h)\n",
        pct(f, 50), pct(f, 99), pct(f, 99.9), pct(f, 100), timer.floor_target_us, Timer::kCalibrateAt,
        f.size());
    const auto& fw_ = timer.floor_wall_us;
    std::printf("  compute floor wall %9.1f %9.1f %9.1f %9.1f\n", pct(fw_, 50), pct(fw_, 99), pct(fw_, 99.9),
                pct(fw_, 100));
  }
  if (replays > 0 && recorder && !recorder->steps.empty())
    timed_replay(*recorder, config_path, replays, !no_floor);
  return r.sim.fell ? 1 : 0;
}
