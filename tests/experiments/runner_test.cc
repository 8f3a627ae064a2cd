// Smoke tests of the experiment runner (tools/experiments/runner.h) at reduced
// size: the firmware cycle against the simulated robot over in-process CAN.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "alloc_guard.h"
#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {
sh::Scenario standing_push(double impulse_Ns, double dir_deg, double duration_s = 3.0) {
  sh::Scenario sc;
  sh::PushSpec p;
  p.t_s = 1.0;
  p.duration_s = 0.1;
  const double f = impulse_Ns / p.duration_s, a = dir_deg * M_PI / 180.0;
  p.force_W_N = {f * std::cos(a), f * std::sin(a), 0.0};
  std::string err;
  EXPECT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/stand_push_forward.json", sc, &err))
      << err;
  sc.duration_s = duration_s;
  sc.pushes = {p};
  return sc;
}
ex::RunOptions options(ex::StandKind k) {
  ex::RunOptions o;
  o.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  o.stand = k;
  o.trace_every = 10;
  return o;
}
// walk_push.json with its push replaced by `impulse_Ns` toward `dir_deg` (0 =
// forward, 90 = left) over 0.1 s at the start of the 5th left swing (0.0 s
// after the lift-off); the robot must walk on: no fall, no trip, still in walk
// mode 3 s later, at least 4 touchdowns after the push.
void expect_walks_on_after_early_push(double impulse_Ns, double dir_deg) {
  sh::Scenario sc;
  std::string err;
  ASSERT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/walk_push.json", sc, &err))
      << err;
  ASSERT_EQ(sc.pushes.size(), 1u);
  sh::PushSpec& p = sc.pushes[0];
  ASSERT_TRUE(p.at_phase);
  ASSERT_EQ(p.occurrence, 5);
  p.delay_s = 0.0;
  p.duration_s = 0.1;
  const double f = impulse_Ns / p.duration_s, a = dir_deg * M_PI / 180.0;
  p.force_W_N = {f * std::cos(a), f * std::sin(a), 0.0};
  ex::RunOptions o = options(ex::StandKind::kPolicy);
  o.trace_every = 0;
  o.end_after_push_s = 3.0;
  ex::RunResult r;
  ASSERT_TRUE(ex::run(sc, o, &r, &err)) << err;
  ASSERT_EQ(r.sim.pushes.size(), 1u);
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_EQ(r.final_mode, "walk");
  EXPECT_NEAR(r.t_end_s, r.first_push_s + 3.0, 0.0051);
  int after = 0;
  for (const ex::WalkEvent& e : r.walk_events) after += (e.touchdown && e.t_s > r.first_push_s) ? 1 : 0;
  EXPECT_GE(after, 4);
}
}  // namespace

// The whole chain runs: the firmware reaches stand through preflight and the
// torque-enable handshake over CAN, frames flow both ways, a small push is
// recovered without a step, and the trace is filled.
TEST(ExperimentRunner, StandingPolicyRecoversASmallPushOverCan) {
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(standing_push(5.0, 0.0), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.stand_is_adapter) << r.stand_controller;
  EXPECT_GE(r.first_stand_s, 0.0);
  EXPECT_GT(r.sim.frames_rx, 1000u);
  EXPECT_GT(r.sim.frames_tx, 1000u);
  ASSERT_EQ(r.sim.pushes.size(), 1u);
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_TRUE(r.recovered);
  EXPECT_FALSE(r.stepped) << r.max_foot_move_m;
  EXPECT_EQ(r.final_mode, "stand");
  ASSERT_GT(r.trace.size(), 50u);
  // The push shows in the ground truth: the CoM moved forward during it.
  double vmax = 0.0;
  for (const auto& row : r.trace) vmax = std::max(vmax, row.vcom_mps[0]);
  EXPECT_GT(vmax, 0.03);
}

// The runner can say "fell": a push far beyond any standing capture limit.
TEST(ExperimentRunner, AHugePushIsNotRecovered) {
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(standing_push(120.0, 0.0), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.recovered && !r.stepped);
}

namespace {
// From rest: stand, then start walking at v_des (and more commands).
sh::Scenario walking(double v_des_mps, double duration_s, std::vector<sh::CommandSpec> more = {}) {
  sh::Scenario sc;
  std::string err;
  EXPECT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/demo_walk.json", sc, &err))
      << err;
  sc.duration_s = duration_s;
  sc.pushes.clear();
  sh::CommandSpec v;
  v.t_s = 0.5;
  v.kind = sh::CommandSpec::Kind::kVdes;
  v.v_des_mps = v_des_mps;
  sh::CommandSpec s;
  s.t_s = 0.5;
  s.kind = sh::CommandSpec::Kind::kStart;
  sc.commands = {v, s};
  for (const auto& c : more) sc.commands.push_back(c);
  return sc;
}
// Mean forward CoM speed (ground truth) over [t0, t1] of the trace.
double mean_speed(const ex::RunResult& r, double t0, double t1) {
  double x0 = NAN, x1 = NAN, ta = 0, tb = 0;
  for (const auto& row : r.trace) {
    if (std::isnan(x0) && row.t_s >= t0) {
      x0 = row.com_m[0];
      ta = row.t_s;
    }
    if (row.t_s <= t1) {
      x1 = row.com_m[0];
      tb = row.t_s;
    }
  }
  return (x1 - x0) / (tb - ta);
}
}  // namespace

// The Simbody robot walks: the firmware's walk mode (estimator -> ICS
// coordinator -> low level) over CAN, from rest to v_des 0.56 m/s, within 5 %
// over the last 3 s of an 8 s walk, stepping all the way.
TEST(ExperimentRunner, FirmwareWalksTheSimbodyRobotAtVdes) {
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(walking(0.56, 8.0), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.walk_is_adapter) << r.walk_controller;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_EQ(r.final_mode, "walk");
  const double v = mean_speed(r, 5.0, 8.0);
  EXPECT_NEAR(v, 0.56, 0.05 * 0.56);
  int steps = 0;
  for (const auto& row : r.trace) steps = std::max(steps, row.walk_steps);
  EXPECT_GE(steps, 10);
}

// Stop: the walk controller switches to the v_des 0 table, ends in double
// support, and the cycle returns to stand; the robot stands still at the end.
TEST(ExperimentRunner, StopEndsInStandWithoutFalling) {
  sh::CommandSpec stop;
  stop.t_s = 4.0;
  stop.kind = sh::CommandSpec::Kind::kStop;
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(walking(0.5, 9.0, {stop}), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_EQ(r.final_mode, "stand");
  EXPECT_LT(std::hypot(r.final_vcom_mps[0], r.final_vcom_mps[1]), 0.1);
}

// The paper's side push while walking: 30 N s to the left, 0.2 s after the
// 5th left lift-off, recovered (walking on, not fallen, no trip).
TEST(ExperimentRunner, WalkingRecoversA30NsSidePush) {
  sh::Scenario sc;
  std::string err;
  ASSERT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/demo_walk.json", sc, &err))
      << err;
  sc.duration_s = 9.0;
  ex::RunResult r;
  ASSERT_TRUE(ex::run(sc, options(ex::StandKind::kPolicy), &r, &err)) << err;
  ASSERT_EQ(r.sim.pushes.size(), 1u);
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_EQ(r.final_mode, "walk");
}

// A push sweep minimum cell: a left-back (112.5 deg) push at
// the start of the left swing (0.0 s after the 5th left lift-off). The push
// makes the left foot land early; the double-support tables then lifted the
// right foot at once although the single-support search put it straight back
// (t_td* ~ 0.01 s, x_td* = -0.25 m): the loaded foot was dragged and the
// supervisor tripped. With
// the walk controller's min_planned_swing_s / abort_unclear_swing /
// latch_touchdown_x_s and the low level's attitude_priority, 18 N s is
// survived.
TEST(ExperimentRunner, WalkingSurvivesAnEarlyLeftBackPush) { expect_walks_on_after_early_push(18.0, 112.5); }

// A push sweep minimum cell: a right-forward (292.5 deg)
// push at the start of the left swing (0.0 s after the 5th left lift-off,
// toward the stance foot). The left foot lands narrow and far ahead, the
// double support that follows lasts ~0.17 s (its tables do not see the legs'
// reach) and the trailing right knee was driven from 0.5 to 0.05 rad: torques
// saturated and a joint-velocity trip followed the lift-off. With the walk controller's liftoff_knee_rad
// (the trailing foot lifts once its knee is straighter than 0.3 rad) 20 N s is
// survived (checked to trip with liftoff_knee_rad = 0 before the sagittal tables
// saw the leg reach; with the reach in the tables it passes without it too).
TEST(ExperimentRunner, WalkingSurvivesAnEarlyRightForwardPush) {
  expect_walks_on_after_early_push(20.0, 292.5);
}

// The sweep's 0 deg, 0.0 s cell: a forward push at the start of the left
// swing. The single-support search put the left foot 0.26 m ahead of the CoM
// (the 0.0-0.63 tables allow x_td to 0.65 m); the swing knee straightened at
// 15 rad/s and the supervisor tripped. With the
// walk controller's max_step_ahead_of_com_m (0.24 m) 20 N s is survived
// (checked to trip with the key at 0).
TEST(ExperimentRunner, WalkingSurvivesAnEarlyForwardPush) { expect_walks_on_after_early_push(20.0, 0.0); }

namespace {
class AllocCounter final : public ex::CycleObserver {
 public:
  void begin() override { guard_ = std::make_unique<stride::test::AllocGuard>(); }
  void end() override {
    allocations += guard_->allocations();
    guard_.reset();
    ++cycles;
  }
  std::uint64_t allocations = 0;
  long cycles = 0;

 private:
  std::unique_ptr<stride::test::AllocGuard> guard_;
};
}  // namespace

// The real cycle code walking the real (simulated) robot does not touch the
// heap: every firmware cycle of a 27 s walk (over 10,000 cycles in walk mode,
// with stance switches, lift-offs and touchdowns) runs under the allocation guard.
TEST(ExperimentRunner, WalkingCyclesDoNotTouchTheHeap) {
  AllocCounter counter;
  ex::RunOptions o = options(ex::StandKind::kPolicy);
  o.observer = &counter;
  o.trace_every = 0;
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(walking(0.56, 27.0), o, &r, &err)) << err;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_EQ(r.final_mode, "walk");
  EXPECT_GT(counter.cycles, 10800);
  EXPECT_EQ(counter.allocations, 0u);
}

// The same with the DCM planner behind the gait (walk.planner "dcm"): the walk
// controller's cycle allocates nothing with either planner.
TEST(ExperimentRunner, WalkingCyclesWithTheDcmPlannerDoNotTouchTheHeap) {
  AllocCounter counter;
  ex::RunOptions o = options(ex::StandKind::kPolicy);
  o.observer = &counter;
  o.trace_every = 0;
  o.planner = stride::firmware::WalkPlanner::kDcm;
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(walking(0.56, 12.0), o, &r, &err)) << err;
  EXPECT_EQ(r.walk_planner, "dcm");
  EXPECT_NE(r.walk_controller.find("DCM"), std::string::npos) << r.walk_controller;
  EXPECT_GT(counter.cycles, 4000);
  EXPECT_EQ(counter.allocations, 0u);
}

// What the experiments read besides the trace: the walk controller's lift-offs
// and touchdowns (alternating, one touchdown per step the controller counts), the
// run ended a set time after the push, and the coordinator's t_td search of one
// single-support cycle after the push (Fig. 4): increasing t_td samples whose
// summed value is the sum of the five subsystems', and whose minimum is where the
// decision was taken (within the refinement between neighbouring samples).
TEST(ExperimentRunner, WalkEventsAndTheCoordinatorsSearchAfterAPush) {
  sh::Scenario sc;
  std::string err;
  ASSERT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/demo_walk.json", sc, &err))
      << err;
  ex::RunOptions o = options(ex::StandKind::kPolicy);
  o.trace_every = 1;
  o.fig4_after_push_s = 0.1;
  o.end_after_push_s = 0.5;
  ex::RunResult r;
  ASSERT_TRUE(ex::run(sc, o, &r, &err)) << err;
  ASSERT_EQ(r.sim.pushes.size(), 1u);
  EXPECT_NEAR(r.first_push_s, r.sim.pushes[0].t_start_s, 0.0051);
  EXPECT_NEAR(r.t_end_s, r.first_push_s + 0.5, 0.0051);  // ended early (the scenario lasts 16 s)
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;

  ASSERT_GE(r.walk_events.size(), 10u);
  int touchdowns = 0;
  for (std::size_t i = 0; i < r.walk_events.size(); ++i) {
    const ex::WalkEvent& e = r.walk_events[i];
    EXPECT_EQ(e.touchdown, i % 2 == 1) << "event " << i;  // lift-off, touchdown, lift-off, ...
    if (i > 0) {
      EXPECT_GT(e.t_s, r.walk_events[i - 1].t_s);
    }
    if (e.touchdown) {
      ++touchdowns;
      EXPECT_EQ(e.foot, r.walk_events[i - 1].foot) << "the lifted foot landed";
      EXPECT_LT(e.foot_m[2], 0.03) << "a touchdown foot is on the ground";
    }
  }
  int steps = 0;
  for (const auto& row : r.trace) steps = std::max(steps, row.walk_steps);
  EXPECT_EQ(touchdowns, steps);

  const ex::Fig4Cycle& f = r.fig4;
  ASSERT_GE(f.t_s, r.first_push_s + 0.1 - 1e-9);
  ASSERT_GE(f.samples.size(), 10u);
  double best = INFINITY;
  std::size_t kb = 0;
  for (std::size_t k = 0; k < f.samples.size(); ++k) {
    const ex::ValueSample& v = f.samples[k];
    if (k > 0) {
      EXPECT_GT(v.t_td_s, f.samples[k - 1].t_td_s);
    }
    const double sum = v.sagittal + v.coronal + v.swing_x + v.swing_y + v.swing_z;
    EXPECT_NEAR(v.total, sum, 1e-4 * std::max(1.0, std::fabs(sum))) << "sample " << k;
    if (v.total < best) {
      best = v.total;
      kb = k;
    }
  }
  const double lo = f.samples[kb > 0 ? kb - 1 : kb].t_td_s,
               hi = f.samples[std::min(kb + 1, f.samples.size() - 1)].t_td_s;
  EXPECT_GE(f.t_decision_s, lo - 1e-6);
  EXPECT_LE(f.t_decision_s, hi + 1e-6);
}
