// Benchmarks of core/policy: ns per table lookup (2-D, 3-D, 4-D; float and
// int16) and the whole coordinator cycle (single and double support), the
// latter with a custom loop that reports median, p99 and p99.9 per cycle.
// Tables: synthetic with the grids of the stored default tables (the real
// blobs when stride_tables_blobs exists is the walker test's job; the sizes,
// hence the cache footprint, are the same).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "../../policy/synthetic.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/grid.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;

const stride::test::Bundle& bundle() {
  static const stride::test::Bundle b = stride::test::make_synthetic_bundle(7);
  return b;
}

template <int R>
void BM_Lookup(benchmark::State& state, const tables::TableView& v, bool quant) {
  std::unique_ptr<stride::test::OwnedTable> q;
  tables::TableView view = v;
  if (quant) {
    stride::test::OwnedTable tmp;
    tmp.view = v;
    tmp.f.resize(v.num_fields);
    for (int f = 0; f < v.num_fields; ++f) {
      const float* d = static_cast<const float*>(v.field_data[f]);
      tmp.f[f].assign(d, d + v.num_points());
    }
    q = stride::test::quantise(tmp);
    view = q->view;
  }
  GridTable<R> g;
  if (GridTable<R>::make(view, 1, &g) != Status::kOk) {
    state.SkipWithError("bad table");
    return;
  }
  std::mt19937 rng(1);
  std::vector<std::array<float, R>> pts(4096);
  for (auto& p : pts)
    for (int k = 0; k < R; ++k)
      p[k] = std::uniform_real_distribution<float>(g.axis_min(k), g.axis_max(k))(rng);
  std::size_t i = 0;
  for (auto _ : state) {
    float x[R];
    for (int k = 0; k < R; ++k) x[k] = pts[i & 4095][k];
    benchmark::DoNotOptimize(g.lookup(0, x));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Lookup2D(benchmark::State& s) {
  // A 2-D slice: the standing tables' shape (61 x 61) from the swing-x fit's grid.
  BM_Lookup<2>(s, bundle().tables.swing_x_fit, s.range(0) != 0);
}
void BM_Lookup3D(benchmark::State& s) { BM_Lookup<3>(s, bundle().tables.swing_x, s.range(0) != 0); }
void BM_Lookup4D(benchmark::State& s) {
  BM_Lookup<4>(s, bundle().tables.sagittal[0].single, s.range(0) != 0);
}
BENCHMARK(BM_Lookup2D)->Arg(0)->Arg(1)->ArgName("int16");
BENCHMARK(BM_Lookup3D)->Arg(0)->Arg(1)->ArgName("int16");
BENCHMARK(BM_Lookup4D)->Arg(0)->Arg(1)->ArgName("int16");

CoordinatorInputs random_inputs(std::mt19937& rng, Phase phase) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto r = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };
  CoordinatorInputs in;
  in.phase = phase;
  in.stance = U(rng) < 0.5 ? Side::kLeft : Side::kRight;
  const double s = in.stance == Side::kLeft ? -1.0 : 1.0;
  in.c_m[0] = r(-0.2, 0.3);
  in.cdot_mps[0] = r(0.0, 1.2);
  in.c_m[1] = s * r(-0.05, 0.25);
  in.cdot_mps[1] = s * r(-0.6, 0.6);
  in.p_swing_m[0] = r(-0.3, 0.5);
  in.p_swing_m[1] = s * r(0.05, 0.45);
  in.p_swing_m[2] = r(0.0, 0.1);
  in.pdot_swing_mps[0] = r(-1.5, 1.5);
  in.pdot_swing_mps[1] = s * r(-1.0, 1.0);
  in.pdot_swing_mps[2] = r(-0.8, 0.8);
  return in;
}

// The whole cycle, timed one call at a time: median, p99, p99.9 (ns) as counters.
void BM_CoordinatorCycle(benchmark::State& state) {
  Coordinator c;
  CoordinatorConfig cfg;
  // Overrides for cost/quality experiments (defaults otherwise).
  if (const char* e = std::getenv("STRIDE_POLICY_SCAN")) cfg.fits.true_scan_stride = std::atoi(e);
  if (const char* e = std::getenv("STRIDE_POLICY_CAND")) cfg.fits.num_candidates = std::atoi(e);
  if (const char* e = std::getenv("STRIDE_POLICY_POLISH")) cfg.fits.polish_iterations = std::atoi(e);
  if (const char* e = std::getenv("STRIDE_POLICY_SEARCH"))
    cfg.search = static_cast<CoordinatorConfig::Search>(std::atoi(e));
  if (Coordinator::build(bundle().tables, cfg, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  const Phase phase = state.range(0) == 0 ? Phase::kSingleSupport : Phase::kDoubleSupport;
  const bool smooth = state.range(1) != 0;
  std::mt19937 rng(3);
  std::vector<CoordinatorInputs> ins(1024);
  for (auto& in : ins) in = random_inputs(rng, phase);
  if (smooth) {
    // Consecutive cycles of a walk: the state moves a little per 2.5 ms (as on
    // the robot, so the tables' working set stays in cache): a slow sweep from
    // one random state to the next over 64 cycles.
    std::vector<CoordinatorInputs> keys(ins.begin(), ins.begin() + 17);
    for (std::size_t i = 0; i < ins.size(); ++i) {
      const CoordinatorInputs& a = keys[i / 64];
      const CoordinatorInputs& b = keys[i / 64 + 1];
      const double f = static_cast<double>(i % 64) / 64.0;
      CoordinatorInputs in = a;
      for (int k = 0; k < 2; ++k) {
        in.c_m[k] = a.c_m[k] + f * (b.c_m[k] - a.c_m[k]);
        in.cdot_mps[k] = a.cdot_mps[k] + f * (b.cdot_mps[k] - a.cdot_mps[k]);
      }
      for (int k = 0; k < 3; ++k) {
        in.p_swing_m[k] = a.p_swing_m[k] + f * (b.p_swing_m[k] - a.p_swing_m[k]);
        in.pdot_swing_mps[k] = a.pdot_swing_mps[k] + f * (b.pdot_swing_mps[k] - a.pdot_swing_mps[k]);
      }
      if (a.stance != b.stance) {
        in.c_m[1] = a.c_m[1];
        in.cdot_mps[1] = a.cdot_mps[1];
        in.p_swing_m[1] = a.p_swing_m[1];
        in.pdot_swing_mps[1] = a.pdot_swing_mps[1];
      }
      ins[i] = in;
    }
  }
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  // Wall time per call (steady_clock) and this thread's CPU time per call
  // (CLOCK_THREAD_CPUTIME_ID: excludes preemption by the other sessions on
  // this shared 2-core machine; run under `chrt -f 50` for clean wall times).
  std::vector<double> ns, cpu;
  // Pre-faulted sample buffers: first-touch page faults while the loop runs
  // would pollute the caches between calls (it made the first benchmark of a
  // run ~1.6x slower than its repetitions).
  ns.assign(1 << 20, 0.0);
  cpu.assign(1 << 20, 0.0);
  std::size_t n_s = 0;
  auto thread_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
  };
  std::size_t i = 0;
  for (auto _ : state) {
    const double c0 = thread_ns();
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c.step(ins[i & 1023], ws, out));
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_ns();
    benchmark::ClobberMemory();
    if (n_s < ns.size()) {
      ns[n_s] = std::chrono::duration<double, std::nano>(t1 - t0).count();
      cpu[n_s] = c1 - c0;
      ++n_s;
    }
    ++i;
  }
  ns.resize(n_s);
  cpu.resize(n_s);
  std::sort(ns.begin(), ns.end());
  std::sort(cpu.begin(), cpu.end());
  auto pct = [](const std::vector<double>& v, double p) {
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
  };
  state.counters["median_ns"] = pct(ns, 0.5);
  state.counters["p99_ns"] = pct(ns, 0.99);
  state.counters["p999_ns"] = pct(ns, 0.999);
  state.counters["max_ns"] = ns.empty() ? 0.0 : ns.back();
  state.counters["cpu_median_ns"] = pct(cpu, 0.5);
  state.counters["cpu_p999_ns"] = pct(cpu, 0.999);
  state.counters["samples"] = static_cast<double>(ns.size());
}
BENCHMARK(BM_CoordinatorCycle)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"double_support", "smooth"})
    ->MinTime(2.0)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
