// The ICS coordinator on synthetic tables: (a) the decision against a brute-force
// minimum of the summed full-table values over a dense (t_td, x_td, y_td) grid;
// frames (the coronal mirror); sagittal switching; double support; bad inputs;
// zero heap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "alloc_guard.h"
#include "brute_force.h"
#include "stride/core/policy/coordinator.h"
#include "synthetic.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;

struct Fixture {
  stride::test::Bundle b = stride::test::make_synthetic_bundle(7);
  Coordinator c;
  Fixture() {
    CoordinatorConfig cfg;
    cfg.terminal_swing.effort_weight = {1e-3, 1e-3, 1e-3};
    EXPECT_EQ(Coordinator::build(b.tables, cfg, &c), Status::kOk);
  }
};

CoordinatorInputs random_single(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto r = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };
  CoordinatorInputs in;
  in.phase = Phase::kSingleSupport;
  in.stance = U(rng) < 0.5 ? Side::kLeft : Side::kRight;
  const double s = in.stance == Side::kLeft ? -1.0 : 1.0;  // world y = s * mirrored y
  in.sagittal_index = U(rng) < 0.5 ? 0 : 1;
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

TEST(Coordinator, DecisionWithinOnePercentOfBruteForceOnSyntheticTables) {
  Fixture f;
  std::mt19937 rng(42);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  stride::test::BruteForceStats stats;
  const int N = 2000;
  for (int i = 0; i < N; ++i) {
    const CoordinatorInputs in = random_single(rng);
    const Status st = f.c.step(in, ws, out);
    ASSERT_TRUE(st == Status::kOk || st == Status::kOutOfRange) << to_string(st);
    const auto bf = stride::test::brute_force(f.c, in, 121, 61, 41);  // 5 ms, 15 mm, 12 mm
    stats.add(f.c, in, out, bf);
    ASSERT_LE(stats.last_excess, 0.01 * bf.range)
        << "state " << i << " t*=" << out.t_decision_s << " x*=" << out.x_td_m << " y*=" << out.y_td_m
        << " bf t=" << bf.t << " x=" << bf.x << " y=" << bf.y << " range " << bf.range;
  }
  std::printf("%s\n", stats.summary().c_str());
}

// kTableScan without its refinement returns the minimum of the summed tables
// over its samples, which contain every t_td node and the brute force's t
// samples below TerminalSwing::start_s; between nodes the per-t minimum is concave in
// t_td. So the brute force (a grid over the same function) can never beat it.
TEST(Coordinator, TableScanIsNeverWorseThanTheBruteForce) {
  stride::test::Bundle b = stride::test::make_synthetic_bundle(7);
  CoordinatorConfig cfg;
  cfg.terminal_swing.effort_weight = {1e-3, 1e-3, 1e-3};
  cfg.scan.refine = false;
  Coordinator c;
  ASSERT_EQ(Coordinator::build(b.tables, cfg, &c), Status::kOk);
  std::mt19937 rng(43);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  stride::test::BruteForceStats stats;
  for (int i = 0; i < 1000; ++i) {
    const CoordinatorInputs in = random_single(rng);
    const Status st = c.step(in, ws, out);
    ASSERT_TRUE(st == Status::kOk || st == Status::kOutOfRange) << to_string(st);
    const auto bf = stride::test::brute_force(c, in, 121, 61, 41);
    stats.add(c, in, out, bf);
    // float rounding only (values ~1..100)
    ASSERT_LE(stats.last_excess, 2e-5 * std::fabs(bf.best) + 1e-5)
        << "state " << i << " t*=" << out.t_decision_s << " bf t=" << bf.t;
    // The per-t outputs hold the scan: their minimum is the decision's value.
    float mn = INFINITY;
    for (int k = 0; k < out.num_samples; ++k) mn = std::min(mn, out.total_value[k]);
    ASSERT_NEAR(mn, out.values.total(), 1e-4f * std::fabs(mn) + 1e-4f) << "state " << i;
  }
  std::printf("kTableScan (no refinement): %s\n", stats.summary().c_str());
}

// The paper's fit-based search (kFits) stays available and within 1 % on the
// synthetic tables.
TEST(Coordinator, FitsSearchWithinOnePercentOfBruteForceOnSyntheticTables) {
  stride::test::Bundle b = stride::test::make_synthetic_bundle(7);
  CoordinatorConfig cfg;
  cfg.terminal_swing.effort_weight = {1e-3, 1e-3, 1e-3};
  cfg.search = CoordinatorConfig::Search::kFits;
  Coordinator c;
  ASSERT_EQ(Coordinator::build(b.tables, cfg, &c), Status::kOk);
  std::mt19937 rng(44);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  stride::test::BruteForceStats stats;
  for (int i = 0; i < 1000; ++i) {
    const CoordinatorInputs in = random_single(rng);
    const Status st = c.step(in, ws, out);
    ASSERT_TRUE(st == Status::kOk || st == Status::kOutOfRange) << to_string(st);
    const auto bf = stride::test::brute_force(c, in, 121, 61, 41);
    stats.add(c, in, out, bf);
    ASSERT_LE(stats.last_excess, 0.01 * bf.range) << "state " << i;
  }
  std::printf("kFits: %s\n", stats.summary().c_str());
}

TEST(Coordinator, CoronalMirrorIsHandledInside) {
  Fixture f;
  std::mt19937 rng(3);
  CoordinatorWorkspace ws;
  CoordinatorOutputs a, b;
  for (int i = 0; i < 200; ++i) {
    CoordinatorInputs in = random_single(rng);
    in.stance = Side::kRight;
    CoordinatorInputs mir = in;  // the same situation with the other foot in stance: world y flips
    mir.stance = Side::kLeft;
    mir.c_m[1] = -in.c_m[1];
    mir.cdot_mps[1] = -in.cdot_mps[1];
    mir.p_swing_m[1] = -in.p_swing_m[1];
    mir.pdot_swing_mps[1] = -in.pdot_swing_mps[1];
    (void)f.c.step(in, ws, a);
    (void)f.c.step(mir, ws, b);
    EXPECT_FLOAT_EQ(a.t_decision_s, b.t_decision_s);
    EXPECT_FLOAT_EQ(a.x_td_m, b.x_td_m);
    EXPECT_FLOAT_EQ(a.y_td_m, -b.y_td_m);
    EXPECT_FLOAT_EQ(a.cddot_des_mps2[0], b.cddot_des_mps2[0]);
    EXPECT_FLOAT_EQ(a.cddot_des_mps2[1], -b.cddot_des_mps2[1]);
    EXPECT_FLOAT_EQ(a.pddot_swing_des_mps2[1], -b.pddot_swing_des_mps2[1]);
    EXPECT_FLOAT_EQ(a.pddot_swing_des_mps2[2], b.pddot_swing_des_mps2[2]);
    // Right stance: the swing side is +y world, so y_td* > 0 (the grid is y_m in [0.05, 0.55]).
    EXPECT_GT(a.y_td_m, 0.0);
  }
}

// The reach bound (CoordinatorInputs::max_step_ahead_of_com_m): the chosen
// x_td is at most the bound (plus one x_td cell: the scan's breakpoints inside
// the cell that straddles it carry only part of the penalty) ahead of the
// CoM's predicted place at the chosen t_td; and the bound does bind (the
// unbounded search chooses longer steps for many of these states).
TEST(Coordinator, ReachBoundKeepsTheStepWithinReachOfTheCom) {
  Fixture f;
  std::mt19937 rng(11);
  CoordinatorWorkspace ws;
  CoordinatorOutputs free_out, out;
  const double d = 0.1, cell = 0.05, w2 = stride::tables::kOmegaSq_1ps2;
  int bound = 0;
  for (int i = 0; i < 300; ++i) {
    CoordinatorInputs in = random_single(rng);
    (void)f.c.step(in, ws, free_out);
    in.max_step_ahead_of_com_m = d;
    (void)f.c.step(in, ws, out);
    auto reach = [&](double t) { return in.c_m[0] + in.cdot_mps[0] * t + 0.5 * w2 * in.c_m[0] * t * t + d; };
    if (free_out.x_td_m > reach(free_out.t_decision_s) + cell) ++bound;
    if (reach(out.t_decision_s) < f.c.xtd_min(in.sagittal_index) + cell) continue;  // no node within reach
    EXPECT_LE(out.x_td_m, reach(out.t_decision_s) + cell + 1e-4) << i;
  }
  EXPECT_GT(bound, 30);
}

// The swing speed bound (CoordinatorInputs::max_swing_speed_mps): the chosen
// x_td is at most the swing foot's x plus the bound times the chosen t_td (plus
// one x_td cell, as for the reach bound); and the bound does bind.
TEST(Coordinator, SwingSpeedBoundKeepsTheStepWithinTheSwingFootsTravel) {
  Fixture f;
  std::mt19937 rng(13);
  CoordinatorWorkspace ws;
  CoordinatorOutputs free_out, out;
  const double v = 1.0, cell = 0.05;
  int bound = 0;
  for (int i = 0; i < 300; ++i) {
    CoordinatorInputs in = random_single(rng);
    (void)f.c.step(in, ws, free_out);
    in.max_swing_speed_mps = v;
    (void)f.c.step(in, ws, out);
    auto travel = [&](double t) { return in.p_swing_m[0] + v * t; };
    if (free_out.x_td_m > travel(free_out.t_decision_s) + cell) ++bound;
    if (travel(out.t_decision_s) < f.c.xtd_min(in.sagittal_index) + cell) continue;  // no node within travel
    EXPECT_LE(out.x_td_m, travel(out.t_decision_s) + cell + 1e-4) << i;
  }
  EXPECT_GT(bound, 30);
}

TEST(Coordinator, LipmAccelerationsFromThePolicyTorques) {
  Fixture f;
  std::mt19937 rng(5);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  const double mh = 78.0 * 0.95, w2 = 9.81 / 0.95;
  for (int i = 0; i < 100; ++i) {
    CoordinatorInputs in = random_single(rng);
    (void)f.c.step(in, ws, out);
    EXPECT_NEAR(out.cddot_des_mps2[0], w2 * in.c_m[0] + out.tau_y_Nm / mh, 1e-5);
    EXPECT_NEAR(out.cddot_des_mps2[1], w2 * in.c_m[1] + out.tau_x_Nm / mh, 1e-5);
    in.phase = Phase::kDoubleSupport;
    (void)f.c.step(in, ws, out);
    EXPECT_NEAR(out.cddot_des_mps2[0], out.tau_y_Nm / mh, 1e-6);
    EXPECT_NEAR(out.cddot_des_mps2[1], out.tau_x_Nm / mh, 1e-6);
    EXPECT_EQ(out.pddot_swing_des_mps2[0], 0.0);
  }
}

TEST(Coordinator, DoubleSupportSearchFindsTheBruteForceMinimum) {
  Fixture f;
  std::mt19937 rng(11);
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  for (int i = 0; i < 500; ++i) {
    CoordinatorInputs in = random_single(rng);
    in.phase = Phase::kDoubleSupport;
    (void)f.c.step(in, ws, out);
    const auto m = Coordinator::mirror(in);
    float best = INFINITY, worst = -INFINITY;
    GridTable<3> sd, cd;
    ASSERT_EQ(GridTable<3>::make(f.b.tables.sagittal[in.sagittal_index].dbl, 2, &sd), Status::kOk);
    ASSERT_EQ(GridTable<3>::make(f.b.tables.coronal_double, 2, &cd), Status::kOk);
    auto total = [&](float t) {
      const float xs[3] = {m.cx, m.vx, t}, xr[3] = {m.cy, m.vy, t};
      return sd.lookup(0, xs) + cd.lookup(0, xr);
    };
    for (int k = 0; k <= 400; ++k) {
      const float v = total(0.2f * k / 400.0f);
      best = std::min(best, v);
      worst = std::max(worst, v);
    }
    EXPECT_LE(total(static_cast<float>(out.t_decision_s)) - best, 0.002f * (worst - best) + 1e-6f);
    EXPECT_NEAR(out.values.total(), total(static_cast<float>(out.t_decision_s)), 1e-4f);
  }
}

// The receding t_t decision at the top of the t_t axis (issue: a walker stalled
// in double support, t_t* = 0.2 s every cycle). A state whose summed double-support
// value falls toward the axis top: without the elapsed time the search re-picks the
// edge forever; with it, t_t* is the minimum over [0, 0.2 - elapsed] and lift-off
// is due within 0.2 s of touchdown.
TEST(Coordinator, DoubleSupportEndsWithinTheTtAxisOnceTheElapsedTimeIsKnown) {
  Fixture f;
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  CoordinatorInputs in;
  in.phase = Phase::kDoubleSupport;
  in.stance = Side::kRight;  // mirrored y = world y
  in.sagittal_index = 0;
  in.c_m[0] = 0.44;  // sagittal prefers t_t ~ 0.19 s
  in.cdot_mps[0] = 0.3;
  in.c_m[1] = 0.1;
  in.cdot_mps[1] = 0.6;  // coronal prefers t_t ~ 0.26 s: beyond the axis
  const auto m = Coordinator::mirror(in);
  GridTable<3> sd, cd;
  ASSERT_EQ(GridTable<3>::make(f.b.tables.sagittal[0].dbl, 2, &sd), Status::kOk);
  ASSERT_EQ(GridTable<3>::make(f.b.tables.coronal_double, 2, &cd), Status::kOk);
  auto total = [&](float t) {
    const float xs[3] = {m.cx, m.vx, t}, xr[3] = {m.cy, m.vy, t};
    return sd.lookup(0, xs) + cd.lookup(0, xr);
  };
  ASSERT_LT(total(0.2f), total(0.19f));  // the value falls toward the edge

  // Unknown elapsed time (the default): the edge, cycle after cycle.
  for (int i = 0; i < 3; ++i) {
    ASSERT_NE(f.c.step(in, ws, out), Status::kNonFinite);
    EXPECT_NEAR(out.t_decision_s, 0.2, 1e-6);
    EXPECT_FALSE(out.transition_due);
  }
  // Known elapsed time: t_t* = the minimum over the remaining horizon, which here
  // is its top, and it counts down with the clock to lift-off at 0.2 s.
  bool lifted = false;
  for (int n = 0; n <= 90; ++n) {
    const double el = 0.0025 * n;
    in.time_in_phase_s = el;
    ASSERT_NE(f.c.step(in, ws, out), Status::kNonFinite);
    const float cap = static_cast<float>(std::max(0.0, 0.2 - el));
    EXPECT_LE(out.t_decision_s, cap + 1e-6) << "elapsed " << el;
    float best = INFINITY;
    for (int k = 0; k <= 400; ++k) {
      const float t = cap * k / 400.0f;
      best = std::min(best, total(t));
    }
    EXPECT_LE(total(static_cast<float>(out.t_decision_s)) - best, 1e-4f) << "elapsed " << el;
    if (out.transition_due) {
      lifted = true;
      EXPECT_GE(el, 0.2 - 0.0025 - 1e-9);
      break;
    }
  }
  EXPECT_TRUE(lifted) << "double support did not end within the t_t axis";

  // A state whose optimum is inside the horizon: the elapsed time changes nothing.
  in.c_m[0] = 0.0;
  in.cdot_mps[1] = 0.0;  // sagittal ~0.10 s, coronal ~0.08 s
  in.time_in_phase_s = -1.0;
  ASSERT_NE(f.c.step(in, ws, out), Status::kNonFinite);
  const double free_t = out.t_decision_s;
  ASSERT_LT(free_t, 0.15);
  in.time_in_phase_s = 0.03;
  ASSERT_NE(f.c.step(in, ws, out), Status::kNonFinite);
  EXPECT_DOUBLE_EQ(out.t_decision_s, free_t);
  // A NaN elapsed time counts as unknown.
  in.time_in_phase_s = std::nan("");
  in.c_m[0] = 0.44;
  in.cdot_mps[1] = 0.6;
  ASSERT_NE(f.c.step(in, ws, out), Status::kNonFinite);
  EXPECT_NEAR(out.t_decision_s, 0.2, 1e-6);
}

TEST(Coordinator, SagittalTableSwitchesAtAnyInstant) {
  Fixture f;
  ASSERT_EQ(f.c.num_sagittal(), 2);
  EXPECT_EQ(f.c.sagittal_index_for(0.25), 0);
  EXPECT_EQ(f.c.sagittal_index_for(0.7), 1);
  CoordinatorWorkspace ws;
  CoordinatorOutputs a, b;
  std::mt19937 rng(9);
  CoordinatorInputs in = random_single(rng);
  in.cdot_mps[0] = 0.45;
  in.sagittal_index = 0;
  EXPECT_EQ(f.c.step(in, ws, a), Status::kOk);
  in.sagittal_index = 1;
  EXPECT_EQ(f.c.step(in, ws, b), Status::kOk);
  // Synthetic policy: tau_y = -200 (v - v_des) - ...: a faster table pushes harder forward.
  EXPECT_GT(b.cddot_des_mps2[0], a.cddot_des_mps2[0]);
  in.sagittal_index = 2;
  EXPECT_EQ(f.c.step(in, ws, a), Status::kInvalidArgument);
}

TEST(Coordinator, NonFiniteInputGivesTheSafeCommand) {
  Fixture f;
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  std::mt19937 rng(1);
  CoordinatorInputs in = random_single(rng);
  in.cdot_mps[1] = NAN;
  EXPECT_EQ(f.c.step(in, ws, out), Status::kNonFinite);
  EXPECT_EQ(out.status, Status::kNonFinite);
  EXPECT_EQ(out.cddot_des_mps2[0], 0.0);
  EXPECT_EQ(out.pddot_swing_des_mps2[2], 0.0);
  EXPECT_FALSE(out.transition_due);
  Coordinator empty;
  EXPECT_EQ(empty.step(in, ws, out), Status::kNotReady);
}

TEST(Coordinator, OutOfRangeStateIsFlaggedAndClamped) {
  Fixture f;
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  std::mt19937 rng(1);
  CoordinatorInputs in = random_single(rng);
  in.cdot_mps[0] = 5.0;  // beyond the cdot_x grid
  EXPECT_EQ(f.c.step(in, ws, out), Status::kOutOfRange);
  EXPECT_TRUE(out.out_of_range & kOorSagittal);
  EXPECT_TRUE(std::isfinite(out.cddot_des_mps2[0]));
}

TEST(Coordinator, TerminalSwingControllerMeetsTheTarget) {
  // Below 0.03 s the swing axes follow the swing DP's terminal problem in
  // continuous time: minimum W6 * int a^2 + W_v v_td^2 to the target. Applying
  // its acceleration at 400 Hz (re-planned every cycle) lands the foot on the
  // target at t_td = 0; the realised cost is the predicted parabola's. Modes:
  // 0 the hard zero-velocity cubic (W_v < 0), 1 the free end (W_v = 0),
  // 2 the default touchdown-velocity cost (between the two).
  Fixture f;
  for (int mode = 0; mode < 3; ++mode) {
    CoordinatorConfig cfg = f.c.config();
    const double wv = mode == 0 ? -1.0 : (mode == 1 ? 0.0 : 0.05);
    cfg.terminal_swing.touchdown_velocity_weight = {wv, wv, wv};
    Coordinator c;
    ASSERT_EQ(Coordinator::build(f.b.tables, cfg, &c), Status::kOk);
    const double dt = 0.0025;
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> U(-1.0f, 1.0f);
    for (int trial = 0; trial < 50; ++trial) {
      float e = 0.02f * U(rng), v = 0.5f * U(rng);
      const float e_start = e, v_start = v;
      double cost = 0.0;
      const int n = 12;  // 0.03 s
      for (int k = 0; k < n; ++k) {
        const float T = static_cast<float>((n - k) * dt);
        const float a = c.terminal_accel(0, e, v, T);
        cost += 1e-3 * a * a * dt;  // W6 = 1e-3 in the fixture
        e += static_cast<float>(dt * v + 0.5 * dt * dt * a);
        v += static_cast<float>(dt * a);
      }
      EXPECT_NEAR(e, 0.0f, 1e-4f);
      if (mode == 0) {
        EXPECT_NEAR(v, 0.0f, 1e-3f);
      }
      if (mode == 2) cost += wv * v * v;
      // The predicted cost of the plan (a cubic sampled at 400 Hz: within 20 %).
      const float predicted = c.terminal_parabola(0, v_start, 0.03f).eval(e_start);
      EXPECT_NEAR(cost, predicted, 0.2 * predicted + 1e-6);
    }
  }
  // The cost's touchdown velocity lies between the hard and the free end's, and
  // the value stays bounded by W_v v0^2 as T -> 0 (the hard cubic's grows like W v0^2 / T).
  CoordinatorConfig hard = f.c.config(), soft = f.c.config();
  hard.terminal_swing.touchdown_velocity_weight = {-1.0, -1.0, -1.0};
  soft.terminal_swing.touchdown_velocity_weight = {0.05, 0.05, 0.05};
  Coordinator ch, cs;
  ASSERT_EQ(Coordinator::build(f.b.tables, hard, &ch), Status::kOk);
  ASSERT_EQ(Coordinator::build(f.b.tables, soft, &cs), Status::kOk);
  const float v0 = 2.0f;
  for (float T : {0.03f, 0.01f, 0.0025f}) {
    const Parabola ph = ch.terminal_parabola(0, v0, T), ps = cs.terminal_parabola(0, v0, T);
    EXPECT_LE(ps.eval(ps.u0), soft.terminal_swing.touchdown_velocity_weight[0] * v0 * v0 + 1e-6) << T;
    EXPECT_NEAR(ph.eval(ph.u0), 1e-3 * v0 * v0 / T, 1e-4) << T;
  }
}

TEST(Coordinator, StepAllocatesNothing) {
  Fixture f;
  std::mt19937 rng(4);
  std::vector<CoordinatorInputs> ins;
  for (int i = 0; i < 1000; ++i) {
    ins.push_back(random_single(rng));
    if (i % 3 == 0) ins.back().phase = Phase::kDoubleSupport;
  }
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  ASSERT_TRUE(stride::test::alloc_hooks_active());
  stride::test::AllocGuard guard;
  for (int rep = 0; rep < 5; ++rep)
    for (const auto& in : ins) (void)f.c.step(in, ws, out);
  EXPECT_EQ(guard.allocations(), 0u);
}

}  // namespace
