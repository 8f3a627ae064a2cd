// The DCM planner (core/dcm/dcm_planner.h), cycle by cycle: the nominal step at
// the nominal DCM, the paper's response to a forward push (longer and sooner),
// the step box and time bounds, left/right mirror symmetry, double support,
// non-finite inputs, configuration errors and the no-heap contract.
#include "stride/core/dcm/dcm_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "alloc_guard.h"

namespace {
using namespace stride::core;
using namespace stride::core::dcm;
using policy::CoordinatorOutputs;
using policy::Phase;
using policy::Side;

constexpr double kV = 0.5;

// Cycle-by-cycle checks: the defaults with the nominal at v_des from the first call
// (no rate limit; NominalSpeedFollowsVdesAtItsRate tests it).
DcmConfig cycle_config() {
  DcmConfig c;
  c.nominal_speed_rate_mps2 = 0.0;
  return c;
}

// A single-support input whose DCM (mirrored) is xi_m at time t_e after lift-off,
// CoM velocity cdot (world-side), swing foot at its lift-off place.
gait::StepPlanInputs single_input(const DcmPlanner& pl, Side stance, double xi_x, double xi_ym, double t_e,
                                  double cdot_x = kV, double cdot_y = 0.0) {
  const double s = stance == Side::kLeft ? -1.0 : 1.0;
  const double w = pl.omega_1ps();
  gait::StepPlanInputs in;
  in.state.phase = Phase::kSingleSupport;
  in.state.stance = stance;
  in.state.cdot_mps[0] = cdot_x;
  in.state.cdot_mps[1] = cdot_y;
  in.state.c_m[0] = xi_x - cdot_x / w;
  in.state.c_m[1] = s * xi_ym - cdot_y / w;
  in.state.p_swing_m[0] = -0.3;
  in.state.p_swing_m[1] = s * 0.2;
  in.v_des_mps = kV;
  in.time_in_phase_s = t_e;
  return in;
}

// The nominal DCM (mirrored) at time t_e of single support.
void nominal_xi(const DcmPlanner& pl, double t_e, double* xi) {
  double u[2], b[2];
  pl.nominal(kV, u, b);
  const double T = pl.config().step_time_nominal_s;
  for (int k = 0; k < 2; ++k) xi[k] = (u[k] + b[k]) * std::exp(-pl.omega_1ps() * (T - t_e));
}

TEST(DcmPlanner, NominalStepAtTheNominalDcm) {
  DcmPlanner pl(cycle_config());
  ASSERT_TRUE(pl.ready());
  const DcmConfig& c = pl.config();
  for (double t_e : {0.0, 0.1, 0.25}) {
    double xi[2];
    nominal_xi(pl, t_e, xi);
    CoordinatorOutputs out;
    ASSERT_EQ(pl.plan(single_input(pl, Side::kRight, xi[0], xi[1], t_e), out), Status::kOk);
    const double L = c.nominal_speed_gain * kV * (c.step_time_nominal_s + c.double_support_s);
    EXPECT_NEAR(out.x_td_m, L, 1e-9) << t_e;
    EXPECT_NEAR(out.y_td_m, c.step_width_nominal_m, 1e-9) << t_e;  // right stance: +y world-side
    EXPECT_NEAR(pl.diagnostics().step_time_s, c.step_time_nominal_s, 1e-9) << t_e;
    EXPECT_NEAR(out.t_decision_s, c.step_time_nominal_s - t_e, 1e-9) << t_e;
    EXPECT_FALSE(out.transition_due);
    // The CoP stays at the stance foot: cddot = omega^2 c.
    const double w2 = pl.omega_1ps() * pl.omega_1ps();
    double in_c[2];
    const auto in = single_input(pl, Side::kRight, xi[0], xi[1], t_e);
    in_c[0] = in.state.c_m[0];
    in_c[1] = in.state.c_m[1];
    EXPECT_NEAR(out.cddot_des_mps2[0], w2 * in_c[0], 1e-9);
    EXPECT_NEAR(out.cddot_des_mps2[1], w2 * in_c[1], 1e-9);
    EXPECT_NEAR(out.tau_x_Nm, 0.0, 1e-6);
    EXPECT_NEAR(out.tau_y_Nm, 0.0, 1e-6);
  }
}

TEST(DcmPlanner, ForwardPushLengthensAndShortensTheStep) {
  DcmPlanner pl(cycle_config());
  double xi[2];
  const double t_e = 0.1;
  nominal_xi(pl, t_e, xi);
  CoordinatorOutputs nom, pushed, big;
  ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0], xi[1], t_e), nom), Status::kOk);
  const double t_nom = pl.diagnostics().step_time_s;
  // +0.3 m/s forward: the DCM moves 0.3/omega ahead.
  const double dxi = 0.3 / pl.omega_1ps();
  ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0] + dxi, xi[1], t_e, kV + 0.3), pushed), Status::kOk);
  const double t_pushed = pl.diagnostics().step_time_s;
  EXPECT_GT(pushed.x_td_m, nom.x_td_m + 0.05);
  EXPECT_LT(t_pushed, t_nom - 1e-4);
  EXPECT_NEAR(pushed.y_td_m, nom.y_td_m, 2e-3);  // coupled only through tau
  // +1.2 m/s: the step length saturates at its bound and the step comes much sooner.
  const double big_dxi = 1.2 / pl.omega_1ps();
  ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0] + big_dxi, xi[1], t_e, kV + 1.2), big), Status::kOk);
  EXPECT_NEAR(big.x_td_m, pl.config().step_length_max_m, 1e-9);
  EXPECT_TRUE(pl.diagnostics().step_x_at_bound);
  EXPECT_LT(pl.diagnostics().step_time_s, t_pushed - 0.02);
  // A lateral push toward the swing side widens the step.
  CoordinatorOutputs lat;
  ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0], xi[1] + 0.1, t_e), lat), Status::kOk);
  EXPECT_LT(lat.y_td_m, nom.y_td_m - 0.05);  // left stance: the swing side is -y
}

TEST(DcmPlanner, BoxAndTimeBoundsHold) {
  DcmPlanner pl(cycle_config());
  const DcmConfig& c = pl.config();
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> X(-0.5, 1.0), Y(-0.4, 0.6), T(0.0, 0.7), V(-1.5, 2.0);
  int at_bound = 0;
  for (int n = 0; n < 3000; ++n) {
    const Side side = n % 2 ? Side::kLeft : Side::kRight;
    const double s = side == Side::kLeft ? -1.0 : 1.0;
    const double t_e = T(rng);
    auto in = single_input(pl, side, X(rng), Y(rng), t_e, V(rng), V(rng));
    CoordinatorOutputs out;
    ASSERT_EQ(pl.plan(in, out), Status::kOk);
    const DcmDiagnostics& d = pl.diagnostics();
    ASSERT_EQ(d.qp_status, QpStatus::kOk);
    EXPECT_GE(out.x_td_m, c.step_length_min_m - 1e-9);
    EXPECT_LE(out.x_td_m, c.step_length_max_m + 1e-9);
    EXPECT_GE(s * out.y_td_m, c.step_width_min_m - 1e-9);
    EXPECT_LE(s * out.y_td_m, c.step_width_max_m + 1e-9);
    EXPECT_GE(d.step_time_s, std::max(c.step_time_min_s, t_e) - 1e-9);
    EXPECT_LE(d.step_time_s, std::max(c.step_time_max_s, t_e) + 1e-9);
    EXPECT_GE(out.t_decision_s, 0.0);
    EXPECT_EQ(out.transition_due, out.t_decision_s <= c.transition_threshold_s);
    // The QP's constraint: u + b = xi(T) with the CoP at the stance foot.
    for (int k = 0; k < 2; ++k) {
      const double xi_T = d.xi_m[k] * std::exp(pl.omega_1ps() * (d.step_time_s - t_e));
      EXPECT_NEAR(d.u_m[k] + d.b_m[k], xi_T, 1e-7 * (1.0 + std::abs(xi_T)));
    }
    // The CoP within the foot.
    EXPECT_LE(std::abs(d.cop_m[0]), c.cop_half_length_m + 1e-12);
    EXPECT_LE(std::abs(d.cop_m[1]), c.cop_half_width_m + 1e-12);
    if (d.step_x_at_bound || d.step_y_at_bound || d.time_at_bound) ++at_bound;
  }
  EXPECT_GT(at_bound, 300);  // the random states reach the bounds often
}

// cop_rate_max_mps: within a phase the CoP moves at most the bound per control period
// (in the foot); off, the same states jump it from the foot's centre to its edge; a new
// phase starts unbounded.
TEST(DcmPlanner, CopRateBoundedWithinAPhase) {
  for (const double rate : {0.0, 1.0}) {
    DcmConfig c = cycle_config();
    c.cop_rate_max_mps = rate;
    DcmPlanner pl(c);
    ASSERT_TRUE(pl.ready());
    const double step = rate * c.control_period_s;
    double xi[2];
    const double t_e = 0.2;
    nominal_xi(pl, t_e, xi);
    CoordinatorOutputs out;
    ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0], xi[1], t_e), out), Status::kOk);
    double last[2] = {pl.diagnostics().cop_m[0], pl.diagnostics().cop_m[1]};
    EXPECT_NEAR(last[1], 0.0, 1e-6);
    // The DCM far toward the swing side: the step widens to its bound and the CoP
    // goes toward the sole's inner edge.
    double max_jump = 0.0;
    for (int n = 0; n < 40; ++n) {
      ASSERT_EQ(pl.plan(single_input(pl, Side::kLeft, xi[0], xi[1] + 0.3, t_e), out), Status::kOk);
      const DcmDiagnostics& d = pl.diagnostics();
      max_jump = std::max({max_jump, std::abs(d.cop_m[0] - last[0]), std::abs(d.cop_m[1] - last[1])});
      EXPECT_LE(std::abs(d.cop_m[0]), c.cop_half_length_m + 1e-12);
      EXPECT_LE(std::abs(d.cop_m[1]), c.cop_half_width_m + 1e-12);
      EXPECT_NEAR(out.tau_x_Nm, -c.mass_kg * c.gravity_mps2 * -1.0 * d.cop_m[1], 1e-9);
      last[0] = d.cop_m[0];
      last[1] = d.cop_m[1];
    }
    EXPECT_NEAR(last[1], c.cop_half_width_m, 1e-9) << rate;  // reached the edge either way
    if (rate > 0.0) {
      EXPECT_LE(max_jump, step + 1e-12);
      // A new phase (the other foot's stance) is not bound to the last one's CoP.
      nominal_xi(pl, t_e, xi);
      ASSERT_EQ(pl.plan(single_input(pl, Side::kRight, xi[0], xi[1], t_e), out), Status::kOk);
      EXPECT_NEAR(pl.diagnostics().cop_m[1], 0.0, 1e-6);
    } else {
      EXPECT_GT(max_jump, 0.02);
    }
  }
}

TEST(DcmPlanner, LeftRightMirrorSymmetry) {
  DcmPlanner left, right;
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> U(-0.3, 0.3), T(0.0, 0.5);
  for (int n = 0; n < 500; ++n) {
    auto in_r = single_input(right, Side::kRight, 0.1 + U(rng), 0.05 + U(rng), T(rng), 0.5 + U(rng), U(rng));
    in_r.state.p_swing_m[0] = U(rng);
    in_r.state.p_swing_m[1] = 0.2 + U(rng);
    in_r.state.p_swing_m[2] = 0.05 + 0.1 * U(rng);
    in_r.state.pdot_swing_mps[0] = U(rng);
    in_r.state.pdot_swing_mps[1] = U(rng);
    in_r.state.pdot_swing_mps[2] = U(rng);
    auto in_l = in_r;
    in_l.state.stance = Side::kLeft;
    in_l.state.c_m[1] = -in_r.state.c_m[1];
    in_l.state.cdot_mps[1] = -in_r.state.cdot_mps[1];
    in_l.state.p_swing_m[1] = -in_r.state.p_swing_m[1];
    in_l.state.pdot_swing_mps[1] = -in_r.state.pdot_swing_mps[1];
    CoordinatorOutputs o_r, o_l;
    ASSERT_EQ(right.plan(in_r, o_r), Status::kOk);
    ASSERT_EQ(left.plan(in_l, o_l), Status::kOk);
    EXPECT_NEAR(o_l.x_td_m, o_r.x_td_m, 1e-12);
    EXPECT_NEAR(o_l.y_td_m, -o_r.y_td_m, 1e-12);
    EXPECT_NEAR(o_l.t_decision_s, o_r.t_decision_s, 1e-12);
    EXPECT_NEAR(o_l.cddot_des_mps2[0], o_r.cddot_des_mps2[0], 1e-9);
    EXPECT_NEAR(o_l.cddot_des_mps2[1], -o_r.cddot_des_mps2[1], 1e-9);
    EXPECT_NEAR(o_l.pddot_swing_des_mps2[0], o_r.pddot_swing_des_mps2[0], 1e-9);
    EXPECT_NEAR(o_l.pddot_swing_des_mps2[1], -o_r.pddot_swing_des_mps2[1], 1e-9);
    EXPECT_NEAR(o_l.pddot_swing_des_mps2[2], o_r.pddot_swing_des_mps2[2], 1e-9);
    EXPECT_NEAR(o_l.tau_x_Nm, -o_r.tau_x_Nm, 1e-6);
    EXPECT_NEAR(o_l.tau_y_Nm, o_r.tau_y_Nm, 1e-6);
  }
}

TEST(DcmPlanner, SwingFootHeadsForTheTargetAndLiftsFirst) {
  DcmPlanner pl(cycle_config());
  double xi[2];
  nominal_xi(pl, 0.0, xi);
  auto in = single_input(pl, Side::kRight, xi[0], xi[1], 0.0);
  CoordinatorOutputs out;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_GT(out.pddot_swing_des_mps2[0], 0.0);  // from behind the stance foot to ahead of it
  EXPECT_GT(out.pddot_swing_des_mps2[2], 0.0);  // up toward the clearance first
  // Late in the swing, above the ground: down.
  nominal_xi(pl, 0.35, xi);
  in = single_input(pl, Side::kRight, xi[0], xi[1], 0.35);
  in.state.p_swing_m[2] = 0.03;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_LT(out.pddot_swing_des_mps2[2], 0.0);
}

TEST(DcmPlanner, TransitionDueAtTheChosenTime) {
  DcmPlanner pl(cycle_config());
  const double T = pl.config().step_time_nominal_s;
  double xi[2];
  nominal_xi(pl, T - 0.01, xi);
  CoordinatorOutputs out;
  ASSERT_EQ(pl.plan(single_input(pl, Side::kRight, xi[0], xi[1], T - 0.01), out), Status::kOk);
  EXPECT_FALSE(out.transition_due);
  EXPECT_TRUE(out.terminal_swing);
  nominal_xi(pl, T - 0.001, xi);
  ASSERT_EQ(pl.plan(single_input(pl, Side::kRight, xi[0], xi[1], T - 0.001), out), Status::kOk);
  EXPECT_TRUE(out.transition_due);
  // Past T_max the step is due at once.
  ASSERT_EQ(pl.plan(single_input(pl, Side::kRight, 0.0, 0.0, pl.config().step_time_max_s + 0.1), out),
            Status::kOk);
  EXPECT_TRUE(out.transition_due);
  EXPECT_NEAR(out.t_decision_s, 0.0, 1e-12);
}

gait::StepPlanInputs double_input(Side stance, double c_x, double c_y, double v_x, double v_y, double t_e) {
  gait::StepPlanInputs in;
  in.state.phase = Phase::kDoubleSupport;
  in.state.stance = stance;
  in.state.c_m[0] = c_x;
  in.state.c_m[1] = c_y;
  in.state.cdot_mps[0] = v_x;
  in.state.cdot_mps[1] = v_y;
  in.v_des_mps = kV;
  in.time_in_phase_s = t_e;
  return in;
}

TEST(DcmPlanner, DoubleSupportNominalAndExtended) {
  // The extension at a tolerance the 6 cm error below exceeds (the shipped one is
  // larger: on the robot the longer double support cost speed and falls).
  DcmConfig cfg = cycle_config();
  cfg.double_support_dcm_tolerance_m = 0.05;
  DcmPlanner pl(cfg);
  const DcmConfig& c = pl.config();
  const double w = pl.omega_1ps();
  double u[2], b[2];
  pl.nominal(kV, u, b);
  // At touchdown on the nominal DCM (xi = b_nom, mirrored; right stance: s = +1).
  const double vx = kV;
  // In the new stance foot's mirror the offset's lateral sign flips (toward the old stance foot).
  auto in = double_input(Side::kRight, b[0] - vx / w, -b[1], vx, 0.0, 0.0);
  pl.on_phase_change(Phase::kDoubleSupport, Side::kRight);
  CoordinatorOutputs out;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(out.t_decision_s, c.double_support_s, 1e-12);
  EXPECT_NEAR(pl.diagnostics().cop_m[0], 0.0, 1e-9);  // CoP at the next stance foot
  EXPECT_NEAR(pl.diagnostics().cop_m[1], 0.0, 1e-6);
  EXPECT_FALSE(out.transition_due);
  EXPECT_DOUBLE_EQ(out.pddot_swing_des_mps2[2], 0.0);
  // The DS law: cddot = tau / (m h).
  EXPECT_NEAR(out.cddot_des_mps2[0], out.tau_y_Nm / (c.mass_kg * c.lipm_height_m), 1e-9);
  in.time_in_phase_s = c.double_support_s;
  in.state.c_m[0] = b[0] * std::exp(w * c.double_support_s) - vx / w;
  in.state.c_m[1] = -b[1] * std::exp(w * c.double_support_s);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_TRUE(out.transition_due);
  // 6 cm from its reference, within reach of the CoP: extended to the maximum.
  in = double_input(Side::kRight, b[0] - vx / w, -b[1] + 0.06, vx, 0.0, 0.0);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_FALSE(pl.diagnostics().cop_clamped);
  EXPECT_NEAR(out.t_decision_s, c.double_support_max_s, 1e-12);
  // Out of the CoP's reach (a lateral push): the shortest double support, a step recovers.
  in = double_input(Side::kRight, 0.0, 0.2, vx, 0.6, 0.0);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(out.t_decision_s, c.double_support_min_s, 1e-12);
  EXPECT_TRUE(pl.diagnostics().cop_clamped);
  // The CoP stays in the two feet's support (the other foot, unknown: beside it at +W mirrored).
  const double* cop = pl.diagnostics().cop_m;
  EXPECT_LE(cop[1], c.step_width_nominal_m + c.cop_half_width_m + 1e-12);
  EXPECT_GE(cop[1], -c.cop_half_width_m - 1e-12);
  EXPECT_LE(std::abs(cop[0]), c.cop_half_length_m + 1e-12);
  // ... and it lifts off at the minimum.
  in.time_in_phase_s = c.double_support_min_s;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_TRUE(out.transition_due);
}

// A touchdown of the right foot (left stance before, swing foot at x_swing_m, 0.2 m
// to the right), then double support on the right foot: the other foot is then
// -x_swing_m ahead and 0.2 m to the left.
void touch_down_right(DcmPlanner& pl, double x_swing_m) {
  pl.on_phase_change(Phase::kSingleSupport, Side::kLeft);
  auto sin = single_input(pl, Side::kLeft, 0.05, 0.05, 0.2);
  sin.state.p_swing_m[0] = x_swing_m;
  CoordinatorOutputs out;
  ASSERT_EQ(pl.plan(sin, out), Status::kOk);
  pl.on_phase_change(Phase::kDoubleSupport, Side::kRight);
}

// Stopping (the gait's stop request, v_des 0) with the feet side by side and the DCM
// inside their support: the double support is held past its longest, no lift-off,
// and the CoP drives the DCM to the feet's midpoint at the DCM gain
// (xi' = omega (xi - r) = -k (xi - centre)). The nominal speed drops to 0 at once
// (not at nominal_speed_rate_mps2). Without the stop the same state lifts off.
TEST(DcmPlanner, StopHoldsTheDoubleSupportWithTheFeetTogether) {
  DcmConfig c;  // the defaults, with the nominal speed's rate limit
  DcmPlanner pl(c);
  const double w = pl.omega_1ps(), k = c.dcm_gain_1ps;
  touch_down_right(pl, 0.0);
  // DCM 8 cm to the left of the right foot, 1 cm ahead (the midpoint: 10 cm left).
  auto in = double_input(Side::kRight, 0.01, 0.08, 0.0, 0.0, 0.0);
  in.v_des_mps = 0.0;
  in.stop_requested = true;
  CoordinatorOutputs out;
  for (double t_e : {0.0, c.double_support_s, c.double_support_max_s, 2.0}) {
    in.time_in_phase_s = t_e;
    ASSERT_EQ(pl.plan(in, out), Status::kOk) << t_e;
    EXPECT_FALSE(out.transition_due) << t_e;
    EXPECT_TRUE(pl.diagnostics().stop_hold) << t_e;
    EXPECT_EQ(pl.diagnostics().v_nominal_mps, 0.0);
    EXPECT_FALSE(pl.diagnostics().cop_clamped);
    const double* cop = pl.diagnostics().cop_m;  // mirrored; right stance: s = +1
    EXPECT_NEAR(w * (0.01 - cop[0]), -k * (0.01 - 0.0), 1e-12);
    EXPECT_NEAR(w * (0.08 - cop[1]), -k * (0.08 - 0.1), 1e-12);
    EXPECT_NEAR(out.cddot_des_mps2[1], w * w * (0.08 - cop[1]), 1e-12);
  }
  // Not stopping: the double support ends at its nominal length.
  in.stop_requested = false;
  in.v_des_mps = kV;
  in.time_in_phase_s = c.double_support_s;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_FALSE(pl.diagnostics().stop_hold);
  EXPECT_TRUE(out.transition_due);
  // A DCM outside the support cannot be stopped there: no hold, the shortest double support.
  in = double_input(Side::kRight, 0.3, 0.08, 0.5, 0.0, 0.0);
  in.v_des_mps = 0.0;
  in.stop_requested = true;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_FALSE(pl.diagnostics().stop_hold);
  EXPECT_NEAR(out.t_decision_s, c.double_support_min_s, 1e-12);
}

// Stopping with the feet apart (the other foot 0.3 m ahead), the DCM inside the
// support: no hold; the shortest double support, then the step that closes the feet.
TEST(DcmPlanner, StopWithTheFeetApartStepsFirst) {
  DcmPlanner pl(cycle_config());
  const DcmConfig& c = pl.config();
  touch_down_right(pl, -0.3);
  auto in = double_input(Side::kRight, 0.1, 0.08, 0.0, 0.0, 0.0);
  in.v_des_mps = 0.0;
  in.stop_requested = true;
  CoordinatorOutputs out;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_FALSE(pl.diagnostics().stop_hold);
  EXPECT_NEAR(out.t_decision_s, c.double_support_min_s, 1e-12);
  in.time_in_phase_s = c.double_support_min_s;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_TRUE(out.transition_due);
}

// swing_landing_height_max_m > 0: the descent ends where the last swing met the
// ground over the stance foot (its last height plus a control period at its last
// vertical speed), held to the bound; learned at touchdowns only (not at an aborted
// swing); 0 (the default): at the stance foot's height.
TEST(DcmPlanner, LandingHeightLearnedAtTouchdowns) {
  DcmConfig c = cycle_config();
  c.swing_landing_height_max_m = 0.02;
  c.swing_landing_speed_mps = 0.2;
  DcmPlanner pl(c);
  CoordinatorOutputs out;
  auto swing_at = [&](Side stance, double z_m, double vz_mps, double t_e) {
    auto in = single_input(pl, stance, 0.05, 0.05, t_e);
    in.state.p_swing_m[2] = z_m;
    in.state.pdot_swing_mps[2] = vz_mps;
    EXPECT_EQ(pl.plan(in, out), Status::kOk);
  };
  pl.on_phase_change(Phase::kSingleSupport, Side::kLeft);
  swing_at(Side::kLeft, 0.02, -0.3, 0.1);
  EXPECT_EQ(pl.diagnostics().landing_height_m, 0.0);  // nothing learned yet
  swing_at(Side::kLeft, 0.006, -0.2, 0.35);
  pl.on_phase_change(Phase::kDoubleSupport, Side::kRight);  // touchdown
  pl.on_phase_change(Phase::kSingleSupport, Side::kRight);
  swing_at(Side::kRight, 0.03, 0.0, 0.3);
  const double h = 0.006 - 0.2 * c.control_period_s;
  EXPECT_NEAR(pl.diagnostics().landing_height_m, h, 1e-12);
  // An aborted swing (back to double support on the same stance foot) teaches nothing.
  swing_at(Side::kRight, 0.004, 0.0, 0.3);
  pl.on_phase_change(Phase::kDoubleSupport, Side::kRight);
  pl.on_phase_change(Phase::kSingleSupport, Side::kRight);
  swing_at(Side::kRight, 0.03, 0.0, 0.3);
  EXPECT_NEAR(pl.diagnostics().landing_height_m, h, 1e-12);
  // Held to the bound.
  swing_at(Side::kRight, 0.05, 0.0, 0.35);
  pl.on_phase_change(Phase::kDoubleSupport, Side::kLeft);
  pl.on_phase_change(Phase::kSingleSupport, Side::kLeft);
  swing_at(Side::kLeft, 0.03, 0.0, 0.3);
  EXPECT_NEAR(pl.diagnostics().landing_height_m, c.swing_landing_height_max_m, 1e-12);
  // Off (the default): the stance foot's height whatever the touchdowns.
  DcmPlanner off(cycle_config());
  auto in = single_input(off, Side::kLeft, 0.05, 0.05, 0.35);
  in.state.p_swing_m[2] = 0.006;
  ASSERT_EQ(off.plan(in, out), Status::kOk);
  off.on_phase_change(Phase::kDoubleSupport, Side::kRight);
  off.on_phase_change(Phase::kSingleSupport, Side::kRight);
  in = single_input(off, Side::kRight, 0.05, 0.05, 0.3);
  ASSERT_EQ(off.plan(in, out), Status::kOk);
  EXPECT_EQ(off.diagnostics().landing_height_m, 0.0);
}

TEST(DcmPlanner, NonFiniteInputGivesTheSafeCommand) {
  DcmPlanner pl(cycle_config());
  double xi[2];
  nominal_xi(pl, 0.1, xi);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int which = 0; which < 5; ++which) {
    auto in = single_input(pl, Side::kLeft, xi[0], xi[1], 0.1);
    if (which == 0) in.state.c_m[0] = nan;
    if (which == 1) in.state.cdot_mps[1] = std::numeric_limits<double>::infinity();
    if (which == 2) in.state.p_swing_m[2] = nan;
    if (which == 3) in.v_des_mps = nan;
    if (which == 4) in.time_in_phase_s = nan;
    CoordinatorOutputs out;
    out.transition_due = true;
    out.cddot_des_mps2[0] = 1.0;
    EXPECT_EQ(pl.plan(in, out), Status::kNonFinite) << which;
    EXPECT_EQ(out.status, Status::kNonFinite);
    EXPECT_EQ(out.cddot_des_mps2[0], 0.0);
    EXPECT_EQ(out.cddot_des_mps2[1], 0.0);
    for (double a : out.pddot_swing_des_mps2) EXPECT_EQ(a, 0.0);
    EXPECT_EQ(out.tau_x_Nm, 0.0);
    EXPECT_EQ(out.tau_y_Nm, 0.0);
    EXPECT_FALSE(out.transition_due);
  }
  // Double support ignores the swing foot but not the CoM.
  auto in = double_input(Side::kLeft, 0.0, 0.0, 0.0, 0.0, 0.0);
  in.state.p_swing_m[0] = nan;
  CoordinatorOutputs out;
  EXPECT_EQ(pl.plan(in, out), Status::kOk);
  in.state.cdot_mps[0] = nan;
  EXPECT_EQ(pl.plan(in, out), Status::kNonFinite);
}

// nominal_speed_gain g scales the nominal gait: the nominal step and offset at v_des
// are those of g v_des without it; the width is left alone.
TEST(DcmPlanner, NominalSpeedGainScalesTheNominalGait) {
  DcmConfig c;
  c.nominal_speed_gain = 1.0;
  const DcmPlanner one(c);
  c.nominal_speed_gain = 1.3;
  const DcmPlanner gained(c);
  for (double v : {0.0, 0.25, 0.8}) {
    double u1[2], b1[2], u2[2], b2[2];
    one.nominal(1.3 * v, u1, b1);
    gained.nominal(v, u2, b2);
    EXPECT_NEAR(u2[0], u1[0], 1e-12) << v;
    EXPECT_NEAR(b2[0], b1[0], 1e-12) << v;
    EXPECT_EQ(u2[1], c.step_width_nominal_m) << v;
    EXPECT_EQ(b2[1], b1[1]) << v;
  }
  double u[2], b[2];
  gained.nominal(0.5, u, b);
  EXPECT_NEAR(u[0], 1.3 * 0.5 * (c.step_time_nominal_s + c.double_support_s), 1e-12);
}

// nominal_speed_rate_mps2: the nominal speed starts at 0 and follows v_des at that
// rate per plan() call (control_period_s each), down as well as up; configure()
// starts it again at 0; 0 follows v_des at once.
TEST(DcmPlanner, NominalSpeedFollowsVdesAtItsRate) {
  DcmConfig c;
  c.nominal_speed_rate_mps2 = 0.8;
  DcmPlanner pl(c);
  ASSERT_TRUE(pl.ready());
  const double dv = c.nominal_speed_rate_mps2 * c.control_period_s;
  CoordinatorOutputs out;
  auto in = single_input(pl, Side::kLeft, 0.05, 0.05, 0.1);
  in.v_des_mps = 0.6;
  for (int n = 1; n <= 400; ++n) {
    ASSERT_EQ(pl.plan(in, out), Status::kOk);
    ASSERT_NEAR(pl.diagnostics().v_nominal_mps, std::min(0.6, n * dv), 1e-12) << n;
  }
  // The nominal step follows the nominal speed, not v_des.
  double u[2], b[2];
  in.v_des_mps = 0.2;
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(pl.diagnostics().v_nominal_mps, 0.6 - dv, 1e-12);
  pl.nominal(0.6 - dv, u, b);
  EXPECT_NEAR(pl.diagnostics().u_nominal_m[0], u[0], 1e-12);
  EXPECT_NEAR(pl.diagnostics().b_nominal_m[0], b[0], 1e-12);
  ASSERT_EQ(pl.configure(c), Status::kOk);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(pl.diagnostics().v_nominal_mps, dv, 1e-12);
  c.nominal_speed_rate_mps2 = 0.0;
  ASSERT_EQ(pl.configure(c), Status::kOk);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_EQ(pl.diagnostics().v_nominal_mps, 0.2);
  c.nominal_speed_rate_mps2 = -1.0;
  EXPECT_EQ(pl.configure(c), Status::kInvalidArgument);
}

// speed_integral_gain_1ps: the correction integrates gain (v_nom - cdot_x) per
// control period, is bounded by speed_correction_max_mps, and is added to the
// nominal speed; configure() starts it again at 0.
TEST(DcmPlanner, IntegralSpeedCorrectionIsBoundedAndAdded) {
  DcmConfig c = cycle_config();
  c.speed_integral_gain_1ps = 0.5;
  c.speed_correction_max_mps = 0.1;
  DcmPlanner pl(c);
  ASSERT_TRUE(pl.ready());
  CoordinatorOutputs out;
  auto in = single_input(pl, Side::kLeft, 0.05, 0.05, 0.1, 0.4);  // walking at 0.4, v_des 0.5
  const double step = c.speed_integral_gain_1ps * (kV - 0.4) * c.control_period_s;
  for (int n = 1; n <= 10; ++n) {
    ASSERT_EQ(pl.plan(in, out), Status::kOk);
    ASSERT_NEAR(pl.diagnostics().v_correction_mps, n * step, 1e-12) << n;
    ASSERT_NEAR(pl.diagnostics().v_nominal_mps, kV + n * step, 1e-12) << n;
  }
  for (int n = 0; n < 20000; ++n) ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(pl.diagnostics().v_correction_mps, c.speed_correction_max_mps, 1e-12);
  double u[2], b[2];
  pl.nominal(kV + c.speed_correction_max_mps, u, b);
  EXPECT_NEAR(pl.diagnostics().u_nominal_m[0], u[0], 1e-12);
  ASSERT_EQ(pl.configure(c), Status::kOk);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_NEAR(pl.diagnostics().v_correction_mps, step, 1e-12);
  c.speed_integral_gain_1ps = 0.0;
  ASSERT_EQ(pl.configure(c), Status::kOk);
  ASSERT_EQ(pl.plan(in, out), Status::kOk);
  EXPECT_EQ(pl.diagnostics().v_correction_mps, 0.0);
  EXPECT_EQ(pl.diagnostics().v_nominal_mps, kV);
}

TEST(DcmPlanner, BadConfigurationIsRefused) {
  DcmConfig c;
  c.step_time_min_s = 0.5;  // above the nominal 0.4
  DcmPlanner pl(c);
  EXPECT_FALSE(pl.ready());
  CoordinatorOutputs out;
  EXPECT_EQ(pl.plan(single_input(pl, Side::kLeft, 0.1, 0.0, 0.0), out), Status::kNotReady);
  EXPECT_EQ(out.cddot_des_mps2[0], 0.0);
  c = DcmConfig{};
  c.weight_tau = 0.0;
  EXPECT_EQ(pl.configure(c), Status::kInvalidArgument);
  c = DcmConfig{};
  c.nominal_speed_gain = 0.0;
  EXPECT_EQ(pl.configure(c), Status::kInvalidArgument);
  c = DcmConfig{};
  c.lipm_height_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pl.configure(c), Status::kInvalidArgument);
  EXPECT_EQ(pl.configure(DcmConfig{}), Status::kOk);
  EXPECT_TRUE(pl.ready());
}

TEST(DcmPlanner, NoHeapInPlan) {
  DcmPlanner pl(cycle_config());
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(-0.3, 0.3), T(0.0, 0.6);
  std::vector<gait::StepPlanInputs> ins;
  for (int n = 0; n < 2000; ++n) {
    const Side side = n % 3 ? Side::kLeft : Side::kRight;
    ins.push_back(n % 4 == 0 ? double_input(side, U(rng), U(rng), 0.5 + U(rng), U(rng), T(rng) * 0.5)
                             : single_input(pl, side, 0.1 + U(rng), U(rng), T(rng), 0.5 + U(rng), U(rng)));
  }
  CoordinatorOutputs out;
  stride::test::AllocGuard guard;
  for (const auto& in : ins) {
    (void)pl.plan(in, out);
    if (in.state.phase == Phase::kDoubleSupport) pl.on_phase_change(Phase::kSingleSupport, in.state.stance);
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

}  // namespace
