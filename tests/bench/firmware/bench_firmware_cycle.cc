// Benchmarks of the firmware's RT path: the whole cycle (15 nodes over four
// in-process CAN buses, decode, supervisor, stand adapter, encode, SYNC) and the
// supervisor's pure checks alone. The fake robot's answer is outside the timing.
// Figures on this shared 2-core machine are noisy.
#include <benchmark/benchmark.h>

#include "rig.h"

namespace fw = stride::firmware;
namespace sv = stride::core::supervisor;

static void BM_FirmwareCycleStand(benchmark::State& state) {
  stride::test::Rig rig;
  if (!rig.run_until(fw::Mode::kStand)) {
    state.SkipWithError("did not reach stand");
    return;
  }
  for (auto _ : state) {
    rig.cycle.cycle(rig.t_ns, rig.timing);
    state.PauseTiming();
    rig.robot.step();
    rig.t_ns += rig.cfg.period_ns;
    state.ResumeTiming();
  }
  if (rig.cycle.mode() != fw::Mode::kStand) state.SkipWithError("left stand");
}
BENCHMARK(BM_FirmwareCycleStand)->Unit(benchmark::kMicrosecond);

static void BM_SupervisorCheck(benchmark::State& state) {
  const auto cfg = stride::test::default_config();
  sv::SupervisorInputs in;
  in.now_ns = 1'000'000'000;
  for (int n = 0; n < 15; ++n) in.nodes[n] = sv::NodeHealth{in.now_ns, true, false, in.now_ns, true};
  in.imu_acc_mps2 = {0, 0, 9.81};
  in.foot_fz_N = {380, 380};
  for (auto _ : state) {
    const sv::Verdict v = sv::check(cfg.limits, in);
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_SupervisorCheck);
