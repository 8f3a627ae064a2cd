// The coordinator's whole cycle on the REAL embedded tables (stride_tables_blobs),
// the single-support searches side by side in one run:
//   search 0 = kTableScan (default: exact minimum of the summed full tables),
//   search 1 = kFits (the paper's fits + re-ranking + polish),
//   search 2, 3 = kTableScan with fewer terminal samples (0.01 s step; none).
// States: a walk (consecutive 400 Hz cycles of the point-mass walker at
// v_des 0.56 with lateral pushes, so the tables' working set moves as on the
// robot) or shuffled single-support states of that walk with random velocity
// offsets and a random sagittal set (cache-unfriendly). Per-call wall time
// (steady_clock) and thread CPU time as median / p99 / p99.9 counters.
// Run under `chrt -f 50` on a loaded machine; quote `uptime` with the figures.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "planner_bench.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/firmware/testing/compute_floor.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;

using stride::bench::Clock;
using stride::bench::elapsed_ns;
using stride::bench::pct;
using stride::bench::put_percentiles;
using stride::bench::Samples;
const stride::bench::RealTables& real() { return stride::bench::real_tables(); }
// Every cycle of the point-mass walk (tests/bench/support/planner_bench.h).
const std::vector<CoordinatorInputs>& walk_states() { return stride::bench::pointmass_walk_states(); }

// search: 0 kTableScan (default), 1 kFits, 2 kTableScan with terminal samples
// every 0.01 s, 3 kTableScan with no terminal samples but TerminalSwing::start_s.
CoordinatorConfig variant(int v) {
  CoordinatorConfig cfg;
  if (v == 1) cfg.search = CoordinatorConfig::Search::kFits;
  if (v == 2) cfg.scan.terminal_step_s = 0.01;
  if (v == 3) cfg.scan.terminal_step_s = 0.0;
  return cfg;
}

void BM_RealCycle(benchmark::State& state) {
  if (real().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  const CoordinatorConfig cfg = variant(static_cast<int>(state.range(0)));
  Coordinator c;
  if (Coordinator::build(real().walking, cfg, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  // 0 walk (all cycles), 1 walk (single support only), 2 shuffled single support, 3 walk (double support
  // only)
  const int mode = static_cast<int>(state.range(1));
  std::vector<CoordinatorInputs> ins;
  for (const auto& in : walk_states())
    if (mode == 0 || (mode == 3) == (in.phase == Phase::kDoubleSupport)) ins.push_back(in);
  if (ins.empty()) {
    state.SkipWithError("no walk states");
    return;
  }
  if (mode == 2) {
    std::mt19937 rng(11);
    std::shuffle(ins.begin(), ins.end(), rng);
    std::uniform_real_distribution<double> U(-0.3, 0.3);
    for (auto& in : ins) {
      in.cdot_mps[0] += U(rng);
      in.cdot_mps[1] += U(rng);
      in.sagittal_index = static_cast<int>(rng() % static_cast<unsigned>(c.num_sagittal()));
    }
  }
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  // Warm-up: the first touch of each table page is a page fault (the firmware
  // prefaults / locks its tables at start-up; the cycle is measured without).
  for (const auto& in : ins) benchmark::DoNotOptimize(c.step(in, ws, out));
  Samples ns, cpu;
  auto thread_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
  };
  std::size_t i = 0;
  const std::size_t n = ins.size();
  for (auto _ : state) {
    const CoordinatorInputs& in = ins[i % n];
    const double c0 = thread_ns();
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(c.step(in, ws, out));
    const auto t1 = Clock::now();
    const double c1 = thread_ns();
    benchmark::ClobberMemory();
    ns.add(elapsed_ns(t0, t1));
    cpu.add(c1 - c0);
    ++i;
  }
  const std::vector<double>& w = ns.sorted();
  const std::vector<double>& u = cpu.sorted();
  put_percentiles(state, "", w);
  state.counters["max_ns"] = w.empty() ? 0.0 : w.back();
  state.counters["cpu_median_ns"] = pct(u, 0.5);
  state.counters["cpu_p999_ns"] = pct(u, 0.999);
  state.counters["samples"] = static_cast<double>(w.size());
}
BENCHMARK(BM_RealCycle)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1, 2, 3}})
    ->ArgNames({"search", "states"})
    ->MinTime(2.0)
    ->Unit(benchmark::kMicrosecond);

// The work per state, without interference: each single-support walk state is
// run 15 times back to back and its fastest run kept; the counters are the
// median and the maximum over states of that minimum (a fixed-work search has
// a narrow spread; the p99.9 of BM_RealCycle above is then machine noise).
void BM_RealCyclePerStateMin(benchmark::State& state) {
  if (real().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  const CoordinatorConfig cfg = variant(static_cast<int>(state.range(0)));
  Coordinator c;
  if (Coordinator::build(real().walking, cfg, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  std::vector<CoordinatorInputs> ins;
  for (const auto& in : walk_states())
    if (in.phase == Phase::kSingleSupport) ins.push_back(in);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  std::vector<double> mins;
  for (auto _ : state) {
    mins.clear();
    for (const auto& in : ins) {
      double best = 1e300;
      for (int r = 0; r < 15; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(c.step(in, ws, out));
        const auto t1 = std::chrono::steady_clock::now();
        benchmark::ClobberMemory();
        best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count());
      }
      mins.push_back(best);
    }
  }
  std::sort(mins.begin(), mins.end());
  if (mins.empty()) return;
  state.counters["state_min_median_ns"] = mins[mins.size() / 2];
  state.counters["state_min_p999_ns"] =
      mins[std::min(mins.size() - 1, static_cast<std::size_t>(0.999 * static_cast<double>(mins.size())))];
  state.counters["state_min_max_ns"] = mins.back();
  state.counters["states"] = static_cast<double>(mins.size());
}
BENCHMARK(BM_RealCyclePerStateMin)
    ->DenseRange(0, 3)
    ->ArgName("search")
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// The coordinator beside the machine's compute floor (firmware/testing compute_floor.h),
// interleaved call by call in one loop: a fixed ALU kernel calibrated to the
// coordinator's median, so both see the same interrupts, hypervisor exits and
// other-core load. floor_p999_ns is the smallest p99.9 that any code of this
// median can have on this machine now; p999_ns / floor_p999_ns is the
// coordinator's own share of its tail. Walk states, single support, default search.
void BM_RealCycleVsFloor(benchmark::State& state) {
  if (real().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  Coordinator c;
  if (Coordinator::build(real().walking, CoordinatorConfig{}, &c) != Status::kOk) {
    state.SkipWithError("build failed");
    return;
  }
  std::vector<CoordinatorInputs> ins;
  for (const auto& in : walk_states())
    if (in.phase == Phase::kSingleSupport) ins.push_back(in);
  if (ins.empty()) {
    state.SkipWithError("no walk states");
    return;
  }
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  auto step = [&](std::size_t i) { benchmark::DoNotOptimize(c.step(ins[i % ins.size()], ws, out)); };
  stride::firmware::ComputeFloor floor;
  floor.calibrate(static_cast<std::int64_t>(stride::bench::median_ns(step, ins.size())));
  Samples ns, fl;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    step(i);
    const auto t1 = Clock::now();
    benchmark::ClobberMemory();
    fl.add(static_cast<double>(floor.timed_run_ns(static_cast<double>(i))));
    ns.add(elapsed_ns(t0, t1));
    ++i;
  }
  const std::vector<double>& w = ns.sorted();
  const std::vector<double>& f = fl.sorted();
  put_percentiles(state, "", w);
  put_percentiles(state, "floor_", f);
  state.counters["p999_over_floor"] = pct(f, 0.999) > 0 ? pct(w, 0.999) / pct(f, 0.999) : 0.0;
  state.counters["samples"] = static_cast<double>(w.size());
}
BENCHMARK(BM_RealCycleVsFloor)->MinTime(4.0)->Unit(benchmark::kMicrosecond);

// Cold caches, as in a phase-change cycle (the phase's tables untouched while the
// other phase ran) or after a sleep on a shared CPU: before each call a 64 MiB
// buffer is streamed through the caches. The coordinator with and without
// CoordinatorConfig::TableScan::prefetch, alternately on the same states (single support of
// the walk, every 20th cycle), so both see the same machine. Wall time, ns.
// cold:0 is the same without the flush (20 passes): what the prefetches cost warm.
void BM_RealCycleColdPrefetch(benchmark::State& state) {
  if (real().st != Status::kOk) {
    state.SkipWithError("embedded tables did not assemble");
    return;
  }
  // 0 no prefetch, 1 prefetch. (Tried: the tables copied into transparent huge
  // pages, MADV_HUGEPAGE: no gain cold, so the cold cost is not the tables' TLB misses.)
  constexpr int kVariants = 2;
  Coordinator c[kVariants];
  for (int k = 0; k < kVariants; ++k) {
    CoordinatorConfig cfg;
    cfg.scan.prefetch = k == 1;
    if (Coordinator::build(real().walking, cfg, &c[k]) != Status::kOk) {
      state.SkipWithError("build failed");
      return;
    }
  }
  std::vector<CoordinatorInputs> ins;
  std::size_t n_single = 0;
  for (const auto& in : walk_states())
    if (in.phase == Phase::kSingleSupport && n_single++ % 20 == 0) ins.push_back(in);
  std::vector<unsigned char> evict(64u << 20, 1);
  volatile unsigned sink = 0;
  auto flush = [&] {
    unsigned acc = 0;
    for (std::size_t i = 0; i < evict.size(); i += 64) acc += evict[i]++;
    sink = sink + acc;
  };
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  const bool cold = state.range(0) == 1;
  std::vector<double> ns[kVariants];
  for (auto _ : state) {
    for (int rep = 0; rep < (cold ? 1 : 20); ++rep) {
      for (const auto& in : ins) {
        for (int k = 0; k < kVariants; ++k) {
          if (cold) flush();
          const auto t0 = std::chrono::steady_clock::now();
          benchmark::DoNotOptimize(c[k].step(in, ws, out));
          ns[k].push_back(
              std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
        }
      }
    }
  }
  for (int k = 0; k < kVariants; ++k) {
    std::sort(ns[k].begin(), ns[k].end());
    const char* tag = k == 0 ? "no_prefetch_" : "prefetch_";
    state.counters[std::string(tag) + "median_ns"] = pct(ns[k], 0.5);
    state.counters[std::string(tag) + "p90_ns"] = pct(ns[k], 0.9);
    state.counters[std::string(tag) + "p99_ns"] = pct(ns[k], 0.99);
  }
  state.counters["median_ratio"] = pct(ns[0], 0.5) > 0 ? pct(ns[1], 0.5) / pct(ns[0], 0.5) : 0.0;
  state.counters["samples"] = static_cast<double>(ns[0].size());
}
BENCHMARK(BM_RealCycleColdPrefetch)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("cold")
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
