// stride-walk-timing: the firmware cycle's compute time while the Simbody robot
// walks (firmware <-> in-process CAN <-> simhost, lockstep, one thread), per
// cycle, as thread CPU time and wall time, split by firmware mode. The CPU
// figures do not count time the thread spent preempted, so on a shared machine
// they are the steadier measure of the code's cost; the wall figures include
// the machine's noise. The simulator's work is outside the measured span.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

double now_s(clockid_t c) {
  timespec t{};
  clock_gettime(c, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

class Timer final : public ex::CycleObserver {
 public:
  void begin() override {
    cpu0_ = now_s(CLOCK_THREAD_CPUTIME_ID);
    wall0_ = now_s(CLOCK_MONOTONIC);
  }
  void end() override {
    cpu_us.push_back(1e6 * (now_s(CLOCK_THREAD_CPUTIME_ID) - cpu0_));
    wall_us.push_back(1e6 * (now_s(CLOCK_MONOTONIC) - wall0_));
  }
  std::vector<double> cpu_us, wall_us;

 private:
  double cpu0_ = 0, wall0_ = 0;
};

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-walk-timing: firmware cycle compute time while the simulated robot walks"};
  std::string scenario_path = std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/demo_walk.json";
  double duration_s = 20.0;
  app.add_option("-s,--scenario", scenario_path, "scenario JSON (default: the walking demo)");
  app.add_option("-d,--duration", duration_s, "simulated seconds");
  CLI11_PARSE(app, argc, argv);
  sh::Scenario sc;
  std::string err;
  if (!sh::loadScenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-walk-timing: %s\n", err.c_str());
    return 2;
  }
  sc.duration_s = duration_s;
  Timer timer;
  ex::RunOptions opt;
  opt.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  opt.trace_every = 1;
  opt.observer = &timer;
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    std::fprintf(stderr, "stride-walk-timing: %s\n", err.c_str());
    return 3;
  }
  // Trace rows are written after each cycle once released from the hoist; the
  // cycles before release are the first ones. Keep the walk-mode cycles.
  const std::size_t n = timer.cpu_us.size(), rows = r.trace.size();
  std::vector<double> cpu, wall, cpu_single, cpu_double;
  for (std::size_t i = 0; i < rows && i < n; ++i) {
    if (r.trace[i].mode != 3) continue;  // firmware::Mode::kWalk
    const double c = timer.cpu_us[n - rows + i];
    cpu.push_back(c);
    wall.push_back(timer.wall_us[n - rows + i]);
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
  return r.sim.fell ? 1 : 0;
}
