// The DP against ground truth (DESIGN.md 3): without control bounds the swing and
// stance problems are linear-quadratic, with exact discrete-time solutions
// (tools/dp/include/stride/dp/lq.h). The DP error must be small and shrink as the
// grid is refined; the measured rates are printed (and stated in tables/README.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "stride/dp/lq.h"
#include "stride/dp/solver.h"

using namespace stride::dp;

namespace {

SolverOptions quiet_opts() {
  SolverOptions o;
  o.threads = 2;
  o.tol = 1e-7;
  return o;
}

double value_at(const OwnedTable& t, std::initializer_list<double> x) {
  std::vector<double> v(x);
  return t.interp(0, v.data());
}

// Swing: max |V_dp - V_lq| over the interior box, relative to the LQ value range there.
struct Err {
  double abs = 0.0, rel = 0.0;
};

SwingSpec swing_spec(SwingSpec::Axis axis, int n, bool residual, double w_td_vel = 0.0) {
  SwingSpec s;
  s.w_touchdown_vel = w_td_vel;
  s.residual_lq = residual;
  s.axis = axis;
  s.name = "test_swing";
  s.num.dt_s = 0.01;
  s.num.n_controls = 21;
  s.num.refine_iterations = 3;
  s.num.fall_value = 1e9;  // no capping: compare the raw LQ cost
  s.t_td_s = {0.0, 0.2, 21};
  s.edot_mps = {-3.0, 3.0, n};
  s.acc_max_mps2 = 2000.0;  // unbounded in effect: the optimum stays far inside
  if (axis == SwingSpec::Axis::kZ) {
    s.e_m = {-0.2, 0.4, n};
    s.w_acc = 1e-3;
    s.w_pos = 50.0;
    s.pos_ref_m = 0.05;
  } else {
    s.e_m = {-0.6, 0.6, n};
    s.w_acc = 2e-3;
  }
  return s;
}

Err swing_error(SwingSpec::Axis axis, int n, bool residual, double w_td_vel = 0.0) {
  const SwingSpec s = swing_spec(axis, n, residual, w_td_vel);
  const OwnedTable t = solve_swing(s, quiet_opts());
  const double gamma = s.model.discount(s.num.dt_s);
  double lo = 1e300, hi = -1e300, err = 0.0;
  for (int k : {10, 20}) {  // t_td = 0.1 s, 0.2 s
    for (double e = -0.15; e <= 0.1501; e += 0.05) {
      for (double v = -0.5; v <= 0.501; v += 0.25) {  // grid points: compare grid values
        const double e0 = axis == SwingSpec::Axis::kZ ? e + 0.1 : e;
        const double ref = lq::swing_cost_to_go(e0, v, k, s.num.dt_s, gamma, s.w_acc, s.w_pos, s.pos_ref_m,
                                                s.w_touchdown_vel);
        const double dp = value_at(t, {e0, v, k * s.num.dt_s});
        lo = std::min(lo, ref);
        hi = std::max(hi, ref);
        err = std::max(err, std::fabs(dp - ref));
      }
    }
  }
  return {err, err / (hi - lo)};
}

}  // namespace

TEST(Lq, SwingKktMatchesClosedForm) {
  const double gamma = std::pow(0.5, 0.01 / 1.4);
  for (int k : {1, 3, 17, 40}) {
    for (double e : {-0.4, 0.0, 0.3}) {
      for (double v : {-1.0, 0.5}) {
        const double a = lq::swing_cost_to_go(e, v, k, 0.01, gamma, 2e-3, 0.0, 0.0);
        const double b = lq::swing_min_energy(e, v, k, 0.01, gamma, 2e-3);
        EXPECT_NEAR(a, b, 1e-9 * (1.0 + b)) << k << " " << e << " " << v;
      }
    }
  }
}

// With the touchdown-velocity cost W v_k^2 (w_pos = 0) the optimum solves two
// linear equations (Lagrange): with c_i = gamma^i dt w_acc, g_i = dt^2 (k - i - 1/2),
// s = v_k and the position multiplier l, a_i = -(l g_i + 2 W dt s) / (2 c_i); the
// constraints sum g_i a_i = -(e0 + v0 k dt) and s = v0 + dt sum a_i fix (l, s).
double swing_td_vel_closed_form(double e0, double v0, int k, double dt, double gamma, double w_acc,
                                double w_td_vel, double* v_td) {
  const double W = std::pow(gamma, k) * w_td_vel, d = e0 + v0 * k * dt;
  double Sgg = 0, Sg1 = 0, S11 = 0, ci = dt * w_acc;
  for (int i = 0; i < k; ++i, ci *= gamma) {
    const double g = dt * dt * (k - i - 0.5);
    Sgg += g * g / (2 * ci);
    Sg1 += g / (2 * ci);
    S11 += 1.0 / (2 * ci);
  }
  // l Sgg + 2 W dt s Sg1 = d ;  dt l Sg1 + (1 + 2 W dt^2 S11) s = v0
  const double a11 = Sgg, a12 = 2 * W * dt * Sg1, a21 = dt * Sg1, a22 = 1 + 2 * W * dt * dt * S11;
  const double det = a11 * a22 - a12 * a21;
  const double l = (d * a22 - a12 * v0) / det, s = (a11 * v0 - a21 * d) / det;
  double cost = W * s * s;
  ci = dt * w_acc;
  for (int i = 0; i < k; ++i, ci *= gamma) {
    const double a = -(l * dt * dt * (k - i - 0.5) + 2 * W * dt * s) / (2 * ci);
    cost += ci * a * a;
  }
  if (v_td) *v_td = s;
  return cost;
}

TEST(Lq, SwingKktWithTouchdownVelocityCostMatchesClosedForm) {
  const double gamma = std::pow(0.5, 0.01 / 1.4);
  for (double w : {0.0, 0.05, 1.0}) {
    for (int k : {1, 3, 17, 40}) {
      for (double e : {-0.4, 0.0, 0.3}) {
        for (double v : {-1.0, 0.5, 2.5}) {
          double a0 = 0.0, s = 0.0;
          const double a = lq::swing_cost_to_go(e, v, k, 0.01, gamma, 2e-3, 0.0, 0.0, w, &a0);
          const double b = swing_td_vel_closed_form(e, v, k, 0.01, gamma, 2e-3, w, &s);
          EXPECT_NEAR(a, b, 1e-9 * (1.0 + b)) << w << " " << k << " " << e << " " << v;
          if (w == 0.0) {
            EXPECT_NEAR(a, lq::swing_min_energy(e, v, k, 0.01, gamma, 2e-3), 1e-9 * (1.0 + b));
          }
        }
      }
    }
  }
  // The cost bounds the touchdown velocity: from rest 0.5 m behind the target
  // in 0.4 s the free end arrives at 1.5 d / T = 1.9 m/s; at w = 0.05 well under half.
  double s0 = 0.0, s1 = 0.0;
  (void)swing_td_vel_closed_form(-0.5, 0.0, 40, 0.01, gamma, 2e-3, 0.0, &s0);
  (void)swing_td_vel_closed_form(-0.5, 0.0, 40, 0.01, gamma, 2e-3, 0.05, &s1);
  EXPECT_GT(s0, 1.8);
  EXPECT_LT(s1, 0.45 * s0);
  EXPECT_GT(s1, 0.0);
}

// The production swing solver interpolates only the residual V - V_LQ: without an
// acceleration bound it must reproduce the LQ value (to the control refinement).
// Plain interpolation of V is also measured: its error shrinks with the grid step at
// the rate printed (about 2: multilinear interpolation of a quadratic).
void swing_case(SwingSpec::Axis axis, const char* label) {
  const Err exact = swing_error(axis, 25, true);
  const Err coarse = swing_error(axis, 25, false);
  const Err fine = swing_error(axis, 49, false);
  const double rate = std::log2(coarse.abs / fine.abs);
  std::printf(
      "%s: residual-LQ DP max|dV| %.3g (%.4f%% of range); plain interpolation %.3g (%.1f%%) at h, "
      "%.3g (%.1f%%) at h/2: rate %.2f\n",
      label, exact.abs, 100 * exact.rel, coarse.abs, 100 * coarse.rel, fine.abs, 100 * fine.rel, rate);
  EXPECT_LT(exact.rel, 1e-3);
  EXPECT_GT(rate, 0.5) << "plain interpolation error must shrink with the grid step";
}

TEST(GroundTruth, SwingXUnboundedMatchesClosedFormLq) { swing_case(SwingSpec::Axis::kX, "swing x"); }
TEST(GroundTruth, SwingZUnboundedMatchesLq) { swing_case(SwingSpec::Axis::kZ, "swing z"); }

// The touchdown-velocity cost enters the analytic terminal layers only; the grid
// layers above inherit it through the residual-LQ interpolation, which must stay
// exact (the LQ value per layer is still a quadratic in (e, edot)).
TEST(GroundTruth, SwingWithTouchdownVelocityCostMatchesLq) {
  for (SwingSpec::Axis axis : {SwingSpec::Axis::kX, SwingSpec::Axis::kZ}) {
    const Err exact = swing_error(axis, 25, true, 0.05);
    std::printf("touchdown-velocity cost 0.05, %s: residual-LQ DP max|dV| %.3g (%.4f%% of range)\n",
                axis == SwingSpec::Axis::kX ? "x" : "z", exact.abs, 100 * exact.rel);
    EXPECT_LT(exact.rel, 1e-3);
  }
}

namespace {

StandSpec stand_spec(int n) {
  StandSpec s;
  s.name = "test_stand";
  s.num.dt_s = 0.01;
  s.num.n_controls = 11;
  s.num.refine_iterations = 2;
  s.num.fall_value = 100.0;
  s.c_m = {-0.3, 0.3, n};
  s.cdot_mps = {-1.5, 1.5, n};
  s.cop_max_m = 3.0;  // |tau| <= 2300 N m: unbounded for the compared states
  s.w_tau = 1.5e-5;
  s.w_pos = 100.0;
  s.w_vel = 1.0;
  return s;
}

Err stand_error(int n) {
  const StandSpec s = stand_spec(n);
  SolverOptions o = quiet_opts();
  o.tol = 1e-6;
  const OwnedTable t = solve_stand(s, o);
  double lo = 1e300, hi = -1e300, err = 0.0;
  for (double c = -0.06; c <= 0.0601; c += 0.02)
    for (double v = -0.3; v <= 0.301; v += 0.1) {
      const double ref = lq::stand_value(s, c, v);
      lo = std::min(lo, ref);
      hi = std::max(hi, ref);
      err = std::max(err, std::fabs(value_at(t, {c, v}) - ref));
    }
  return {err, err / (hi - lo)};
}

}  // namespace

TEST(GroundTruthRefinement, StandingWithoutTorqueBoundMatchesRiccati) {
  const Err coarse = stand_error(21);
  const Err fine = stand_error(41);
  const double rate = std::log2(coarse.abs / fine.abs);
  std::printf("standing: max|dV| %.3g (%.2f%% of range) at h, %.3g (%.2f%%) at h/2: rate %.2f\n", coarse.abs,
              100 * coarse.rel, fine.abs, 100 * fine.rel, rate);
  EXPECT_LT(fine.abs, 0.6 * coarse.abs);
  EXPECT_GT(rate, 1.0);
}

namespace {

StanceSpec stance_spec(int n, StanceSpec::Plane plane) {
  StanceSpec s;
  s.plane = plane;
  s.name = "test_stance";
  s.num.dt_s = 0.02;
  s.num.n_controls = 11;
  s.num.refine_iterations = 2;
  s.num.fall_value = 100.0;  // float32 tables: keep values O(1..100) so that tol 1e-5 is reachable
  s.t_td_s = {0.0, 0.4, 21};
  s.t_t_s = {0.0, 0.1, 6};
  s.cop_max_m = s.ds_cop_max_m = 3.0;  // no torque bound in effect
  s.w_tau = 1.5e-5;
  if (plane == StanceSpec::Plane::kSagittal) {
    s.c_m = {-0.5, 0.5, n};
    s.cdot_mps = {-0.5, 1.5, n};
    s.p_td_m = {-0.2, 0.8, (n - 1) / 2 + 1};
    s.w_vel = 10.0;
  } else {
    s.c_m = {-0.3, 0.5, n};
    s.cdot_mps = {-1.0, 1.0, n};
    s.p_td_m = {0.0, 0.6, (n - 1) / 2 + 1};
    s.w_vel = 0.0;
    s.w_pos = 100.0;
    s.pos_ref_m = 0.1;
  }
  return s;
}

Err stance_error(int n, StanceSpec::Plane plane) {
  const StanceSpec s = stance_spec(n, plane);
  const double vref = plane == StanceSpec::Plane::kSagittal ? 0.5 : 0.0;
  SolverOptions o = quiet_opts();
  o.tol = 1e-5;
  o.max_iterations = 300;
  const StanceResult r = solve_stance(s, vref, o);
  EXPECT_TRUE(r.report.converged) << r.report.summary();
  const lq::StanceLq ref(s, vref);
  double lo = 1e300, hi = -1e300, err = 0.0;
  // Double support at the nominal entry (t_t = 0.1 s) and single support at lift-off
  // (t_td = 0.4 s) at the best p_td: the states a walking robot visits.
  const bool sag = plane == StanceSpec::Plane::kSagittal;
  for (double c = -0.1; c <= 0.1001; c += 0.05)
    for (double v = -0.2; v <= 0.2001; v += 0.1) {
      const double cc = sag ? c : c + 0.1, vv = sag ? v + 0.5 : v;
      const double want = ref.dbl(cc, vv, 5);
      const double got = value_at(r.dbl, {cc, vv, 0.1});
      lo = std::min(lo, want);
      hi = std::max(hi, want);
      err = std::max(err, std::fabs(got - want));
    }
  return {err, err / (hi - lo)};
}

}  // namespace

TEST(GroundTruthRefinement, SagittalStanceWithoutTorqueBoundMatchesPeriodicRiccati) {
  const Err coarse = stance_error(17, StanceSpec::Plane::kSagittal);
  const Err fine = stance_error(33, StanceSpec::Plane::kSagittal);
  const double rate = std::log2(coarse.abs / fine.abs);
  std::printf("sagittal stance: max|dV| %.3g (%.2f%% of range) at h, %.3g (%.2f%%) at h/2: rate %.2f\n",
              coarse.abs, 100 * coarse.rel, fine.abs, 100 * fine.rel, rate);
  // Plain multilinear interpolation of a quadratic value over a 0.02 s step: the
  // error is the h^2/dt interpolation bias (measured rates 1.3..1.8, see tables/README.md).
  EXPECT_LT(fine.abs, 0.5 * coarse.abs);
  EXPECT_LT(fine.abs, 0.25);
  EXPECT_GT(rate, 1.0);
}

TEST(GroundTruthRefinement, CoronalStanceWithoutTorqueBoundMatchesPeriodicRiccati) {
  const Err coarse = stance_error(17, StanceSpec::Plane::kCoronal);
  const Err fine = stance_error(33, StanceSpec::Plane::kCoronal);
  const double rate = std::log2(coarse.abs / fine.abs);
  std::printf("coronal stance: max|dV| %.3g (%.2f%% of range) at h, %.3g (%.2f%%) at h/2: rate %.2f\n",
              coarse.abs, 100 * coarse.rel, fine.abs, 100 * fine.rel, rate);
  // Plain multilinear interpolation of a quadratic value over a 0.02 s step: the
  // error is the h^2/dt interpolation bias (measured rates 1.3..1.8, see tables/README.md).
  EXPECT_LT(fine.abs, 0.5 * coarse.abs);
  EXPECT_LT(fine.abs, 0.25);
  EXPECT_GT(rate, 1.0);
}
