// Benchmarks of core/policy: ns per table lookup (2-D, 3-D, 4-D; float and
// int16) and the whole coordinator cycle (single and double support), the
// latter with a custom loop that reports median, p99 and p99.9 per cycle.
// Tables: synthetic with the grids of the stored default tables (the real
// blobs when stride_tables_blobs exists is the walker test's job; the sizes,
// hence the cache footprint, are the same).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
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
void BM_Lookup4D(benchmark::State& s) { BM_Lookup<4>(s, bundle().tables.sagittal[0].single, s.range(0) != 0); }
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
  if (Coordinator::build(bundle().tables, CoordinatorConfig{}, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  const Phase phase = state.range(0) == 0 ? Phase::kSingleSupport : Phase::kDoubleSupport;
  std::mt19937 rng(3);
  std::vector<CoordinatorInputs> ins(1024);
  for (auto& in : ins) in = random_inputs(rng, phase);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c.step(ins[i & 1023], ws, out));
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::ClobberMemory();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    ++i;
  }
  std::sort(ns.begin(), ns.end());
  auto pct = [&](double p) { return ns.empty() ? 0.0 : ns[std::min(ns.size() - 1, static_cast<std::size_t>(p * ns.size()))]; };
  state.counters["median_ns"] = pct(0.5);
  state.counters["p99_ns"] = pct(0.99);
  state.counters["p999_ns"] = pct(0.999);
  state.counters["max_ns"] = ns.empty() ? 0.0 : ns.back();
  state.counters["samples"] = static_cast<double>(ns.size());
}
BENCHMARK(BM_CoordinatorCycle)->Arg(0)->Arg(1)->ArgName("double_support")->MinTime(2.0)->Unit(benchmark::kMicrosecond);

}  // namespace
