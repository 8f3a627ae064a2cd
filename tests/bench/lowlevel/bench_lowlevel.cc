// One control cycle's core computation: state estimation (two forward
// kinematics passes), the mass matrix (CRBA) and bias (RNEA), the force
// distribution and DBFC of the low-level controller. Target: the
// whole cycle median <= 15 us; every benchmark fails if it touches the heap.
#include <benchmark/benchmark.h>

#include <cmath>

#include "alloc_guard.h"
#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"

namespace {

using namespace stride::core;
using namespace stride::core::model;

// A bent-knee standing measurement with a little motion.
estimation::Measurements make_meas(double t, double fz_right) {
  estimation::Measurements m;
  m.t_s = t;
  for (int l = 0; l < 2; ++l) {
    m.joint_pos_rad[static_cast<std::size_t>(4 * l + 1)] = -0.35 + 0.01 * std::sin(10 * t);
    m.joint_pos_rad[static_cast<std::size_t>(4 * l + 3)] = 0.7;
    m.joint_vel_radps[static_cast<std::size_t>(4 * l + 1)] = 0.1 * std::cos(10 * t);
  }
  m.foot_force_W_N[0] = {0, 0, 765.0 - fz_right};
  m.foot_force_W_N[1] = {0, 0, fz_right};
  return m;
}

template <class F>
void run_guarded(benchmark::State& state, F&& f) {
  std::uint64_t allocs = 0;
  for (auto _ : state) {
    stride::test::AllocGuard g;
    f();
    allocs += g.allocations();
  }
  if (allocs != 0) state.SkipWithError("heap allocation on the control path");
  state.counters["heap_allocs"] = static_cast<double>(allocs);
}

void BM_Dynamics(benchmark::State& state) {
  Model model;
  Data d;
  VecQ q = VecQ::Zero();
  q[0] = 1.0;
  q[6] = 0.85;
  q[kQLeftKnee] = 0.7;
  VecU u = VecU::Constant(0.1);
  run_guarded(state, [&] {
    q[kQRightKnee] += 1e-9;
    forward_kinematics(model, q, u, d);
    mass_matrix(model, d);
    bias_forces(model, d);
    benchmark::DoNotOptimize(d.M(3, 3));
  });
}
BENCHMARK(BM_Dynamics);

void BM_Estimation(benchmark::State& state) {
  Model model;
  estimation::StateEstimator est(model);
  (void)est.reset(make_meas(0.0, 380));
  double t = 0;
  run_guarded(state, [&] {
    t += 0.0025;
    benchmark::DoNotOptimize(est.update(make_meas(t, 380)));
  });
}
BENCHMARK(BM_Estimation);

// The full cycle: estimation + M, h + force distribution + DBFC + limits.
void cycle_bench(benchmark::State& state, double fz_right, bool lift_right) {
  Model model;
  estimation::StateEstimator est(model);
  lowlevel::LowLevelController ctl(model);
  (void)est.reset(make_meas(0.0, 380));
  lowlevel::LowLevelCommand cmd;
  cmd.cddot_x_des_mps2 = 0.1;
  cmd.lift[1] = lift_right;
  cmd.pddot_swing_des_W_mps2 = Vec3(0.5, 0, 1.0);
  lowlevel::LowLevelOutput out;
  double t = 0;
  run_guarded(state, [&] {
    t += 0.0025;
    (void)est.update(make_meas(t, fz_right));
    benchmark::DoNotOptimize(ctl.step(est.estimate(), est.data(), cmd, 0.0025, out));
    benchmark::DoNotOptimize(out.tau_Nm[0]);
  });
}
void BM_CycleDoubleSupport(benchmark::State& state) { cycle_bench(state, 380, false); }
void BM_CycleSingleSupport(benchmark::State& state) { cycle_bench(state, 380, true); }
BENCHMARK(BM_CycleDoubleSupport);
BENCHMARK(BM_CycleSingleSupport);

void BM_ForceDistribution(benchmark::State& state) {
  lowlevel::ForceDistributionConfig cfg;
  lowlevel::ForceDistribution out;
  double k = 0;
  run_guarded(state, [&] {
    k += 1e-6;
    benchmark::DoNotOptimize(lowlevel::distribute_forces(cfg, Vec3(20, 5, 765), Vec3(3, 10 + k, 1),
                                                         Vec3(0.02, 0.01, 0.95), Vec3(0, 0.1, 0),
                                                         Vec3(0, -0.1, 0), out));
  });
}
BENCHMARK(BM_ForceDistribution);

}  // namespace
