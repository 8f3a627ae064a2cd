// Benchmarks of the table layer: validating an embedded blob at start-up, and the
// two DP solvers on the same small stance grid (their ratio is the speed ratio
// quoted in tables/README.md; `stride-dp compare` measures it on any spec).
#include <benchmark/benchmark.h>

#include "stride/core/tables/blob.h"
#include "stride/dp/solver.h"
#include "stride/tables/blobs.h"

namespace ct = stride::core::tables;
using namespace stride::dp;

static void BM_LoadSagittalSingleBlob(benchmark::State& st) {
  const auto* b = stride::tables::find_embedded_blob("sagittal_single_v0.56");
  if (b == nullptr) {
    st.SkipWithError("no embedded sagittal_single_v0.56");
    return;
  }
  ct::TableExpectation e;
  e.subsystem = ct::Subsystem::kSagittalSingle;
  e.rank = 4;
  for (auto _ : st) {
    ct::TableView v;
    benchmark::DoNotOptimize(ct::load_table(b->data, b->size, e, &v));
  }
  st.SetBytesProcessed(static_cast<int64_t>(st.iterations() * b->size));
}
BENCHMARK(BM_LoadSagittalSingleBlob)->Unit(benchmark::kMillisecond);

static StanceSpec small_sagittal() {
  StanceSpec s;
  s.name = "bench";
  s.num.dt_s = 0.02;
  s.num.n_controls = 7;
  s.num.refine_iterations = 0;
  s.t_td_s = {0.0, 0.5, 26};
  s.t_t_s = {0.0, 0.16, 9};
  s.c_m = {-0.35, 0.45, 17};
  s.cdot_mps = {-0.6, 1.8, 17};
  s.p_td_m = {-0.25, 0.65, 10};
  return s;
}

static void BM_StanceSolver(benchmark::State& st) {
  const StanceSpec s = small_sagittal();
  SolverOptions o;
  o.threads = 2;
  o.tol = 1e-5;
  o.method = st.range(0) == 0 ? Method::kFast : Method::kRandomAction;
  o.ra_quiet_sweeps = 40;
  SolveReport last;
  for (auto _ : st) {
    StanceResult r = solve_stance(s, 0.56, o);
    last = r.report;
    benchmark::DoNotOptimize(r.single.fields[0].data());
  }
  st.counters["iterations"] = last.iterations;
  st.counters["backups"] = static_cast<double>(last.backups);
  st.counters["converged"] = last.converged ? 1 : 0;
  st.SetLabel(o.method == Method::kFast ? "fast" : "random-action");
}
BENCHMARK(BM_StanceSolver)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);
