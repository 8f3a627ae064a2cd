// Per-cycle cost of the two step planners in one run, interleaved call by call so
// that both see the same machine: DcmPlanner::plan on the states of a 20 s DCM
// walk of the LIPM point mass at 0.5 m/s with a lateral and a forward push
// (tests/dcm/lipm_walk.h), Coordinator::step (default kTableScan, embedded tables)
// on the states of the point-mass walker at v_des 0.56 with lateral pushes (as
// tests/bench/policy/policy_real_bench.cc), and the compute floor
// (firmware/testing compute_floor.h) calibrated to each planner's median. Wall time
// (steady_clock), ns: median, p99, p99.9 per planner and per floor.
// Run under `chrt -f 50` on a loaded machine; quote `uptime` with the figures.
#include <benchmark/benchmark.h>

#include <vector>

#include "lipm_walk.h"
#include "planner_bench.h"
#include "stride/core/dcm/dcm_planner.h"
#include "stride/core/policy/coordinator.h"
#include "stride/firmware/testing/compute_floor.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;
using stride::bench::Clock;
using stride::bench::elapsed_ns;
using stride::bench::put_percentiles;
using stride::bench::real_tables;
using stride::bench::Samples;
using stride::core::dcm::DcmPlanner;

const std::vector<gait::StepPlanInputs>& dcm_states() {
  static const std::vector<gait::StepPlanInputs> v = [] {
    std::vector<gait::StepPlanInputs> r;
    DcmPlanner pl;
    (void)stride::test::walk(pl, 20.0, 0.5, {{8.2, {0.0, 0.4}}, {14.1, {0.6, 0.0}}}, &r);
    return r;
  }();
  return v;
}

void BM_PlannersVsFloor(benchmark::State& state) {
  if (real_tables().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  Coordinator c;
  if (Coordinator::build(real_tables().walking, CoordinatorConfig{}, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  const auto& ics = stride::bench::pointmass_walk_states();
  const auto& dcm = dcm_states();
  if (ics.empty() || dcm.empty()) {
    state.SkipWithError("no walk states");
    return;
  }
  CoordinatorWorkspace ws;
  CoordinatorOutputs out_i, out_d;
  DcmPlanner pl;
  // plan() notes the walk's phase changes from its inputs (no on_phase_change calls here).
  auto plan = [&](std::size_t i) {
    const gait::StepPlanInputs& in = dcm[i % dcm.size()];
    benchmark::DoNotOptimize(pl.plan(in, out_d));
  };
  auto step = [&](std::size_t i) { benchmark::DoNotOptimize(c.step(ics[i % ics.size()], ws, out_i)); };
  const double med_d = stride::bench::median_ns(plan, dcm.size());
  const double med_i = stride::bench::median_ns(step, ics.size());
  stride::firmware::ComputeFloor floor_d, floor_i;
  floor_d.calibrate(static_cast<std::int64_t>(med_d));
  floor_i.calibrate(static_cast<std::int64_t>(med_i));
  Samples td, ti, fd, fi;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    plan(i);
    const auto t1 = Clock::now();
    benchmark::ClobberMemory();
    fd.add(static_cast<double>(floor_d.timed_run_ns(static_cast<double>(i))));
    const auto t2 = Clock::now();
    step(i);
    const auto t3 = Clock::now();
    benchmark::ClobberMemory();
    fi.add(static_cast<double>(floor_i.timed_run_ns(static_cast<double>(i))));
    td.add(elapsed_ns(t0, t1));
    ti.add(elapsed_ns(t2, t3));
    ++i;
  }
  const double n = static_cast<double>(td.size());
  put_percentiles(state, "dcm_", td.sorted());
  put_percentiles(state, "dcm_floor_", fd.sorted());
  put_percentiles(state, "ics_", ti.sorted());
  put_percentiles(state, "ics_floor_", fi.sorted());
  state.counters["samples"] = n;
}
BENCHMARK(BM_PlannersVsFloor)->MinTime(4.0)->Unit(benchmark::kMicrosecond);

// The DCM planner alone, by phase (0 all cycles, 1 single support, 2 double support).
void BM_DcmPlan(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  std::vector<gait::StepPlanInputs> ins;
  for (const auto& in : dcm_states())
    if (mode == 0 || (mode == 2) == (in.state.phase == Phase::kDoubleSupport)) ins.push_back(in);
  if (ins.empty()) {
    state.SkipWithError("no walk states");
    return;
  }
  DcmPlanner pl;
  CoordinatorOutputs out;
  Samples ns;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(pl.plan(ins[i % ins.size()], out));
    const auto t1 = Clock::now();
    benchmark::ClobberMemory();
    ns.add(elapsed_ns(t0, t1));
    ++i;
  }
  const std::vector<double>& v = ns.sorted();
  put_percentiles(state, "", v);
  state.counters["max_ns"] = v.empty() ? 0.0 : v.back();
  state.counters["samples"] = static_cast<double>(v.size());
}
BENCHMARK(BM_DcmPlan)->DenseRange(0, 2)->ArgName("states")->MinTime(2.0)->Unit(benchmark::kMicrosecond);

}  // namespace
