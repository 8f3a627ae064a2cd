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

#include <algorithm>
#include <chrono>
#include <vector>

#include "stride/pointmass/walker.h"
#include "lipm_walk.h"
#include "stride/core/dcm/dcm_planner.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/firmware/testing/compute_floor.h"
#include "stride/tables/blobs.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;
using stride::core::dcm::DcmPlanner;

struct RealTables {
  PolicyTables walking;
  StandingTables standing;
  AssemblyReport report;
  Status st = Status::kNotReady;
  RealTables() { st = assemble_policy_tables(stride::tables::embedded_blobs(), &walking, &standing, &report); }
};
const RealTables& real() {
  static const RealTables r;
  return r;
}

const std::vector<CoordinatorInputs>& ics_states() {
  static const std::vector<CoordinatorInputs> v = [] {
    std::vector<CoordinatorInputs> r;
    Coordinator c;
    if (Coordinator::build(real().walking, CoordinatorConfig{}, &c) != Status::kOk) return r;
    stride::pointmass::PointMassWalker w(c);
    w.v_des_mps = 0.56;
    double next_push = 3.0, dir = 1.0;
    while (w.s.t_s < 20.0 && w.step()) {
      r.push_back(w.inputs());
      if (w.s.t_s >= next_push) {
        w.push(0.0, dir * 0.38);
        dir = -dir;
        next_push += 3.0;
      }
    }
    return r;
  }();
  return v;
}

const std::vector<gait::StepPlanInputs>& dcm_states() {
  static const std::vector<gait::StepPlanInputs> v = [] {
    std::vector<gait::StepPlanInputs> r;
    DcmPlanner pl;
    (void)stride::test::walk(pl, 20.0, 0.5, {{8.2, {0.0, 0.4}}, {14.1, {0.6, 0.0}}}, &r);
    return r;
  }();
  return v;
}

double pct(const std::vector<double>& v, double p) {
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

template <class F>
double median_ns(F&& f, std::size_t n) {
  std::vector<double> t;
  for (std::size_t i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f(i);
    t.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

void BM_PlannersVsFloor(benchmark::State& state) {
  if (real().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  Coordinator c;
  if (Coordinator::build(real().walking, CoordinatorConfig{}, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  const auto& ics = ics_states();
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
  const double med_d = median_ns(plan, dcm.size());
  const double med_i = median_ns(step, ics.size());
  stride::firmware::ComputeFloor floor_d, floor_i;
  floor_d.calibrate(static_cast<std::int64_t>(med_d));
  floor_i.calibrate(static_cast<std::int64_t>(med_i));
  const std::size_t cap = 1 << 20;
  std::vector<double> td(cap), ti(cap), fd(cap), fi(cap);
  std::size_t n = 0, i = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    plan(i);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::ClobberMemory();
    const double f_d = static_cast<double>(floor_d.timed_run_ns(static_cast<double>(i)));
    const auto t2 = std::chrono::steady_clock::now();
    step(i);
    const auto t3 = std::chrono::steady_clock::now();
    benchmark::ClobberMemory();
    const double f_i = static_cast<double>(floor_i.timed_run_ns(static_cast<double>(i)));
    if (n < cap) {
      td[n] = std::chrono::duration<double, std::nano>(t1 - t0).count();
      ti[n] = std::chrono::duration<double, std::nano>(t3 - t2).count();
      fd[n] = f_d;
      fi[n] = f_i;
      ++n;
    }
    ++i;
  }
  for (auto* v : {&td, &ti, &fd, &fi}) {
    v->resize(n);
    std::sort(v->begin(), v->end());
  }
  state.counters["dcm_median_ns"] = pct(td, 0.5);
  state.counters["dcm_p99_ns"] = pct(td, 0.99);
  state.counters["dcm_p999_ns"] = pct(td, 0.999);
  state.counters["dcm_floor_median_ns"] = pct(fd, 0.5);
  state.counters["dcm_floor_p999_ns"] = pct(fd, 0.999);
  state.counters["ics_median_ns"] = pct(ti, 0.5);
  state.counters["ics_p99_ns"] = pct(ti, 0.99);
  state.counters["ics_p999_ns"] = pct(ti, 0.999);
  state.counters["ics_floor_median_ns"] = pct(fi, 0.5);
  state.counters["ics_floor_p999_ns"] = pct(fi, 0.999);
  state.counters["samples"] = static_cast<double>(n);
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
  std::vector<double> ns(1 << 20);
  std::size_t n = 0, i = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(pl.plan(ins[i % ins.size()], out));
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::ClobberMemory();
    if (n < ns.size()) ns[n++] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    ++i;
  }
  ns.resize(n);
  std::sort(ns.begin(), ns.end());
  state.counters["median_ns"] = pct(ns, 0.5);
  state.counters["p99_ns"] = pct(ns, 0.99);
  state.counters["p999_ns"] = pct(ns, 0.999);
  state.counters["max_ns"] = ns.empty() ? 0.0 : ns.back();
  state.counters["samples"] = static_cast<double>(n);
}
BENCHMARK(BM_DcmPlan)->DenseRange(0, 2)->ArgName("states")->MinTime(2.0)->Unit(benchmark::kMicrosecond);

}  // namespace

