// The fast solver (backward induction along t_td / t_t, outer iteration over steps)
// and the paper's random-action value iteration reach the same table on one grid:
// max |dV| <= 1% of the value range. Both report convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "stride/dp/solver.h"

using namespace stride::dp;

namespace {

StanceSpec small_stance(StanceSpec::Plane plane) {
  StanceSpec s;
  s.plane = plane;
  s.name = "agree";
  s.num.dt_s = 0.02;
  s.num.n_controls = 7;
  s.num.refine_iterations = 0;  // both solvers choose among the same candidates
  s.t_td_s = {0.0, 0.5, 26};
  s.t_t_s = {0.0, 0.16, 9};
  s.nominal_ss_s = 0.4;
  s.nominal_ds_s = 0.1;
  if (plane == StanceSpec::Plane::kSagittal) {
    s.c_m = {-0.35, 0.45, 17};
    s.cdot_mps = {-0.6, 1.8, 17};
    s.p_td_m = {-0.25, 0.65, 10};
  } else {
    s.c_m = {-0.25, 0.4, 17};
    s.cdot_mps = {-1.2, 1.2, 17};
    s.p_td_m = {0.05, 0.55, 11};
    s.cop_max_m = s.ds_cop_max_m = 0.05;
    s.w_pos = 100.0;
    s.pos_ref_m = 0.1;
    s.w_vel = 0.0;
    s.td_weight = 100.0;
    s.td_min_m = 0.18;
  }
  return s;
}

void agree(StanceSpec::Plane plane, double vref) {
  const StanceSpec s = small_stance(plane);
  SolverOptions o;
  o.threads = 2;
  o.tol = 1e-5;
  o.method = Method::kFast;
  const StanceResult fast = solve_stance(s, vref, o);
  o.method = Method::kRandomAction;
  o.ra_quiet_sweeps = 40;
  const StanceResult ra = solve_stance(s, vref, o);
  std::printf("%s\n%s\n", fast.report.summary().c_str(), ra.report.summary().c_str());
  ASSERT_TRUE(fast.report.converged);
  ASSERT_TRUE(ra.report.converged);
  EXPECT_EQ(fast.report.history.size(), static_cast<std::size_t>(fast.report.iterations));
  double lo = 1e300, hi = -1e300, d = 0.0;
  for (std::size_t i = 0; i < fast.single.fields[0].size(); ++i) {
    lo = std::min(lo, static_cast<double>(fast.single.fields[0][i]));
    hi = std::max(hi, static_cast<double>(fast.single.fields[0][i]));
    d = std::max(d, std::fabs(static_cast<double>(fast.single.fields[0][i]) - ra.single.fields[0][i]));
  }
  for (std::size_t i = 0; i < fast.dbl.fields[0].size(); ++i) {
    d = std::max(d, std::fabs(static_cast<double>(fast.dbl.fields[0][i]) - ra.dbl.fields[0][i]));
  }
  std::printf(
      "max|dV| = %.3g = %.3f%% of the value range %.3g; fast used %.3g backups, random action %.3g "
      "(%.1fx); wall %.3f s vs %.3f s\n",
      d, 100.0 * d / (hi - lo), hi - lo, static_cast<double>(fast.report.backups),
      static_cast<double>(ra.report.backups),
      static_cast<double>(ra.report.backups) / static_cast<double>(fast.report.backups), fast.report.wall_s,
      ra.report.wall_s);
  EXPECT_LE(d, 0.01 * (hi - lo));
  EXPECT_GT(ra.report.backups, fast.report.backups) << "the fast solver should need fewer backups";
}

}  // namespace

TEST(SolverAgreement, SagittalFastAndRandomActionAgree) { agree(StanceSpec::Plane::kSagittal, 0.56); }
TEST(SolverAgreement, CoronalFastAndRandomActionAgree) { agree(StanceSpec::Plane::kCoronal, 0.0); }

TEST(SolverAgreement, StandingFastAndRandomActionAgree) {
  StandSpec s;
  s.name = "agree_stand";
  s.num.n_controls = 11;
  s.num.refine_iterations = 0;
  s.c_m = {-0.3, 0.3, 21};
  s.cdot_mps = {-1.5, 1.5, 21};
  SolverOptions o;
  o.threads = 2;
  o.tol = 1e-5;
  SolveReport ra_rep, fast_rep;
  const OwnedTable fast = solve_stand(s, o, &fast_rep);
  o.method = Method::kRandomAction;
  o.ra_quiet_sweeps = 40;
  const OwnedTable ra = solve_stand(s, o, &ra_rep);
  ASSERT_TRUE(fast_rep.converged);
  ASSERT_TRUE(ra_rep.converged);
  double lo = 1e300, hi = -1e300, d = 0.0;
  for (std::size_t i = 0; i < fast.fields[0].size(); ++i) {
    lo = std::min(lo, static_cast<double>(fast.fields[0][i]));
    hi = std::max(hi, static_cast<double>(fast.fields[0][i]));
    d = std::max(d, std::fabs(static_cast<double>(fast.fields[0][i]) - ra.fields[0][i]));
  }
  EXPECT_LE(d, 0.01 * (hi - lo));
}

TEST(SolverAgreement, WarmStartedSpeedSetEqualsColdSolves) {
  const StanceSpec s = small_stance(StanceSpec::Plane::kSagittal);
  SolverOptions o;
  o.threads = 2;
  o.tol = 1e-5;
  const std::vector<double> speeds = {0.25, 0.56, 1.0};
  const std::vector<StanceResult> warm = solve_stance_set(s, speeds, o);
  ASSERT_EQ(warm.size(), speeds.size());
  for (std::size_t k = 0; k < speeds.size(); ++k) {
    const StanceResult cold = solve_stance(s, speeds[k], o);
    ASSERT_TRUE(warm[k].report.converged);
    double lo = 1e300, hi = -1e300, d = 0.0;
    for (std::size_t i = 0; i < cold.single.fields[0].size(); ++i) {
      lo = std::min(lo, static_cast<double>(cold.single.fields[0][i]));
      hi = std::max(hi, static_cast<double>(cold.single.fields[0][i]));
      d = std::max(d, std::fabs(static_cast<double>(cold.single.fields[0][i]) - warm[k].single.fields[0][i]));
    }
    EXPECT_LE(d, 0.001 * (hi - lo)) << speeds[k];
    if (k > 0) {
      EXPECT_LE(warm[k].report.iterations, cold.report.iterations) << speeds[k];
    }
  }
}
