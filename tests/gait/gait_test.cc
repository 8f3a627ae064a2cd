// The gait state machine (core/gait) transition by transition, on synthetic
// estimates, with a scripted step planner (each transition in isolation), and
// once with the real IcsPlanner on synthetic tables.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "alloc_guard.h"
#include "stride/core/dcm/dcm_planner.h"
#include "stride/core/gait/gait.h"
#include "stride/core/gait/ics_planner.h"
#include "synthetic.h"

namespace {

using namespace stride::core;
using namespace stride::core::gait;
namespace mdl = stride::core::model;
using estimation::Estimate;
using lowlevel::LowLevelCommand;
using policy::CoordinatorInputs;
using policy::CoordinatorOutputs;

constexpr double kDt = 0.0025;

// A planner with scripted outputs, one per phase; records what it was given.
class FakePlanner final : public StepPlanner {
 public:
  CoordinatorOutputs single{}, dbl{};
  std::vector<StepPlanInputs> calls;
  std::vector<std::pair<Phase, Side>> changes;
  std::vector<double> index_queries;
  int index = 0;
  Status status = Status::kOk;
  Status plan(const StepPlanInputs& in, CoordinatorOutputs& out) noexcept override {
    calls.push_back(in);
    out = in.state.phase == Phase::kSingleSupport ? single : dbl;
    out.phase = in.state.phase;
    out.status = status;
    return status;
  }
  void on_phase_change(Phase p, Side s) noexcept override { changes.emplace_back(p, s); }
  int sagittal_index_for(double v) const noexcept override {
    const_cast<FakePlanner*>(this)->index_queries.push_back(v);
    return index;
  }
};

// Standing, both feet loaded: left foot at y +0.1, right at -0.1, the CoM 2 cm
// to the left (the left foot is nearer: the next stance foot), knees bent.
Estimate standing() {
  Estimate e;
  e.q = mdl::VecQ::Zero();
  e.u = mdl::VecU::Zero();
  e.q[mdl::kQLeftKnee] = e.q[mdl::kQRightKnee] = 0.6;
  e.contact = {true, true};
  e.com_W_m = mdl::Vec3(0.0, 0.02, 0.9);
  e.comdot_W_mps = mdl::Vec3::Zero();
  e.p_W_foot_m = {mdl::Vec3(0.0, 0.1, 0.0), mdl::Vec3(0.0, -0.1, 0.0)};
  e.v_W_foot_mps = {mdl::Vec3::Zero(), mdl::Vec3::Zero()};
  e.heading_rad = 0.0;
  return e;
}

struct Rig {
  GaitConfig cfg{};
  GaitState st{};
  GaitWorkspace ws{};
  FakePlanner planner;
  Estimate e = standing();
  LowLevelCommand cmd{};
  double t_s = 10.0;
  double v_des = 0.5;
  Rig() {
    planner.single.t_decision_s = 0.3;
    planner.dbl.t_decision_s = 0.1;
    planner.single.cddot_des_mps2[0] = 1.0;
    planner.single.pddot_swing_des_mps2[0] = 2.0;
    planner.single.pddot_swing_des_mps2[1] = 0.5;
    planner.single.pddot_swing_des_mps2[2] = -1.0;
    planner.dbl.cddot_des_mps2[0] = 0.25;
    planner.dbl.cddot_des_mps2[1] = -0.125;
  }
  void reset() { gait_reset(e, t_s, st); }
  // Advances the clock one period and steps.
  Status step() {
    t_s += kDt;
    return gait_step(cfg, e, GaitInputs{t_s, kDt, v_des}, planner, st, ws, cmd);
  }
  const GaitTelemetry& tel() const { return st.telemetry; }
  // Puts the gait in single support on the left foot (a lift-off of the right foot now).
  void lift_off() {
    reset();
    t_s += cfg.min_double_support_s;
    planner.dbl.transition_due = true;
    ASSERT_EQ(step(), Status::kOk);
    ASSERT_EQ(tel().phase, Phase::kSingleSupport);
    planner.dbl.transition_due = false;
    e.contact[1] = false;
  }
};

TEST(GaitReset, DoubleSupportOnTheFootNearerTheCom) {
  Rig r;
  r.reset();
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.tel().stance, Side::kLeft);
  r.e.com_W_m.y() = -0.03;
  r.reset();
  EXPECT_EQ(r.tel().stance, Side::kRight);
  EXPECT_EQ(r.tel().steps, 0);
  EXPECT_FALSE(r.st.stop_requested);
}

TEST(GaitLiftOff, WhenThePlannersLiftOffIsDueAfterTheShortestDoubleSupport) {
  Rig r;
  r.reset();
  r.planner.dbl.transition_due = true;
  ASSERT_EQ(r.step(), Status::kOk);  // 2.5 ms after touchdown: too soon
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_FALSE(r.cmd.lift[0] || r.cmd.lift[1]);
  r.planner.dbl.transition_due = false;
  r.t_s += r.cfg.min_double_support_s;
  ASSERT_EQ(r.step(), Status::kOk);  // late enough but not due
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  r.planner.dbl.transition_due = true;
  r.planner.calls.clear();
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport);
  EXPECT_EQ(r.tel().stance, Side::kLeft);
  EXPECT_TRUE(r.cmd.lift[1]);  // the trailing (right) foot
  EXPECT_FALSE(r.cmd.lift[0]);
  EXPECT_DOUBLE_EQ(r.tel().time_in_phase_s, 0.0);
  // This cycle's command is planned in the new phase: two planner passes.
  ASSERT_EQ(r.planner.calls.size(), 2u);
  EXPECT_EQ(r.planner.calls[0].state.phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.planner.calls[1].state.phase, Phase::kSingleSupport);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.x(), 2.0);
  ASSERT_FALSE(r.planner.changes.empty());
  EXPECT_EQ(r.planner.changes.back().first, Phase::kSingleSupport);
  EXPECT_EQ(r.tel().reach_liftoffs, 0);
}

TEST(GaitLiftOff, DeferredWhileThePlannedSwingIsShorterThanMinPlannedSwing) {
  Rig r;
  r.reset();
  r.t_s += 0.1;
  r.planner.dbl.transition_due = true;
  r.planner.single.t_decision_s = r.cfg.min_planned_swing_s - 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.tel().deferred_liftoffs, 1);
  EXPECT_NEAR(r.tel().time_in_phase_s, 0.1 + kDt, 1e-12);  // the double support goes on
  EXPECT_FALSE(r.cmd.lift[0] || r.cmd.lift[1]);
  EXPECT_DOUBLE_EQ(r.cmd.cddot_x_des_mps2, 0.25);  // the double-support pass's command
  EXPECT_DOUBLE_EQ(r.tel().out.t_decision_s, 0.1);
  ASSERT_EQ(r.step(), Status::kOk);  // the check repeats every cycle
  EXPECT_EQ(r.tel().deferred_liftoffs, 2);
  r.planner.single.t_decision_s = r.cfg.min_planned_swing_s + 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport);
  EXPECT_EQ(r.tel().deferred_liftoffs, 2);
  // Off (0): the short swing starts.
  Rig q;
  q.cfg.min_planned_swing_s = 0.0;
  q.reset();
  q.t_s += 0.1;
  q.planner.dbl.transition_due = true;
  q.planner.single.t_decision_s = 0.05;
  ASSERT_EQ(q.step(), Status::kOk);
  EXPECT_EQ(q.tel().phase, Phase::kSingleSupport);
}

TEST(GaitLiftOff, ReachLiftOffWhenTheTrailingKneeIsStraight) {
  Rig r;
  r.reset();
  r.t_s += 0.05;
  r.e.q[mdl::kQRightKnee] = r.cfg.liftoff_knee_rad + 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  r.e.q[mdl::kQLeftKnee] = 0.1;  // the stance knee does not count
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  r.e.q[mdl::kQRightKnee] = r.cfg.liftoff_knee_rad - 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport);
  EXPECT_TRUE(r.cmd.lift[1]);
  EXPECT_EQ(r.tel().reach_liftoffs, 1);
}

TEST(GaitTouchdown, OnlyAfterMinSwingAndClearance) {
  Rig r;
  r.lift_off();
  const int steps0 = r.tel().steps;
  // Raise the swing foot above the clearance, then let it touch early.
  r.e.p_W_foot_m[1].z() = r.cfg.min_clearance_m + 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  r.e.p_W_foot_m[1].z() = 0.0;
  r.e.contact[1] = true;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport) << "touchdown before min_swing_s";
  r.t_s += r.cfg.min_swing_s;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.tel().stance, Side::kRight);  // the swing foot is the new stance foot
  EXPECT_EQ(r.tel().steps, steps0 + 1);
  EXPECT_EQ(r.planner.changes.back(), std::make_pair(Phase::kDoubleSupport, Side::kRight));
  EXPECT_DOUBLE_EQ(r.tel().time_in_phase_s, 0.0);
  EXPECT_FALSE(r.cmd.lift[0] || r.cmd.lift[1]);
}

TEST(GaitTouchdown, NotWithoutClearance) {
  Rig r;
  r.cfg.abort_unclear_swing = false;
  r.lift_off();
  r.e.p_W_foot_m[1].z() = r.cfg.min_clearance_m - 0.002;
  ASSERT_EQ(r.step(), Status::kOk);
  r.e.contact[1] = true;
  r.t_s += r.cfg.min_swing_s;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport);
  EXPECT_EQ(r.tel().steps, 0);
}

TEST(GaitAbortedSwing, BackToDoubleSupportOnTheSameFoot) {
  Rig r;
  r.lift_off();
  r.e.contact[1] = true;  // the lifted foot still carries load, never rose
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport) << "the last plan's touchdown is far";
  r.planner.single.t_decision_s = r.cfg.min_planned_swing_s - 0.01;
  ASSERT_EQ(r.step(), Status::kOk);  // this cycle's plan is the short one...
  EXPECT_EQ(r.tel().phase, Phase::kSingleSupport);
  ASSERT_EQ(r.step(), Status::kOk);  // ...the next cycle acts on it
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.tel().stance, Side::kLeft);
  EXPECT_EQ(r.tel().aborted_swings, 1);
  EXPECT_EQ(r.tel().steps, 0);
  // Off: the swing goes on.
  Rig q;
  q.cfg.abort_unclear_swing = false;
  q.lift_off();
  q.e.contact[1] = true;
  q.planner.single.t_decision_s = 0.05;
  ASSERT_EQ(q.step(), Status::kOk);
  ASSERT_EQ(q.step(), Status::kOk);
  EXPECT_EQ(q.tel().phase, Phase::kSingleSupport);
  EXPECT_EQ(q.tel().aborted_swings, 0);
}

TEST(GaitLatch, ThePlannerGetsTheLatchAndTheHeldPlaceBack) {
  Rig r;
  r.lift_off();
  const StepPlanInputs& first = r.planner.calls.back();
  EXPECT_DOUBLE_EQ(first.state.latch_x_td_below_s, r.cfg.latch_touchdown_x_s);
  EXPECT_FALSE(first.state.latched_x_td_valid);
  // The planner latches (its outputs say so): the gait passes it back.
  r.planner.single.x_td_latched = true;
  r.planner.single.x_td_m = 0.31;
  const double t_td_held = r.t_s + 0.04;
  r.planner.single.latched_t_td_s = t_td_held;
  ASSERT_EQ(r.step(), Status::kOk);
  r.planner.single.x_td_latched = false;  // a planner that would forget: the gait holds it
  ASSERT_EQ(r.step(), Status::kOk);
  const CoordinatorInputs& in = r.planner.calls.back().state;
  EXPECT_TRUE(in.latched_x_td_valid);
  EXPECT_DOUBLE_EQ(in.latched_x_td_m, 0.31);
  EXPECT_EQ(in.latched_t_td_s, t_td_held);
  EXPECT_DOUBLE_EQ(in.now_s, r.t_s);
  // A new swing starts unlatched.
  r.e.p_W_foot_m[1].z() = 0.05;
  ASSERT_EQ(r.step(), Status::kOk);
  r.e.contact[1] = true;
  r.t_s += r.cfg.min_swing_s;
  ASSERT_EQ(r.step(), Status::kOk);
  ASSERT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.planner.calls.back().state.latch_x_td_below_s, 0.0) << "no latch in double support";
  r.t_s += r.cfg.min_double_support_s;
  r.planner.dbl.transition_due = true;
  ASSERT_EQ(r.step(), Status::kOk);
  ASSERT_EQ(r.tel().phase, Phase::kSingleSupport);
  EXPECT_FALSE(r.planner.calls.back().state.latched_x_td_valid);
  // Off (0): never asked.
  Rig q;
  q.cfg.latch_touchdown_x_s = 0.0;
  q.lift_off();
  EXPECT_EQ(q.planner.calls.back().state.latch_x_td_below_s, 0.0);
}

TEST(GaitFaults, MaxSwingAndMaxDoubleSupport) {
  Rig r;
  r.lift_off();
  r.t_s += r.cfg.max_swing_s - 2 * kDt;
  EXPECT_EQ(r.step(), Status::kOk);
  r.t_s += 2 * kDt;
  EXPECT_EQ(r.step(), Status::kInfeasible);
  Rig d;
  d.reset();
  d.t_s += d.cfg.max_double_support_s - 2 * kDt;
  EXPECT_EQ(d.step(), Status::kOk);
  d.t_s += 2 * kDt;
  EXPECT_EQ(d.step(), Status::kInfeasible);
  // While stopping a long double support is the point.
  Rig s;
  s.reset();
  s.st.stop_requested = true;
  s.t_s += 5.0;
  EXPECT_EQ(s.step(), Status::kOk);
  // A planner's error is the gait's.
  Rig p;
  p.reset();
  p.planner.status = Status::kNonFinite;
  EXPECT_EQ(p.step(), Status::kNonFinite);
  p.planner.status = Status::kOutOfRange;
  EXPECT_EQ(p.step(), Status::kOk);
}

TEST(GaitSpeed, RampAndTableIndex) {
  Rig r;
  r.cfg.v_des_ramp_mps2 = 1.0;
  r.planner.index = 3;
  r.reset();
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_NEAR(r.tel().v_cmd_mps, 1.0 * kDt, 1e-15);
  for (int i = 0; i < 10; ++i) ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_NEAR(r.tel().v_cmd_mps, 11 * kDt, 1e-12);
  EXPECT_DOUBLE_EQ(r.planner.index_queries.back(), r.tel().v_cmd_mps);
  EXPECT_DOUBLE_EQ(r.planner.calls.back().v_des_mps, r.tel().v_cmd_mps);
  EXPECT_EQ(r.planner.calls.back().state.sagittal_index, 3);
  EXPECT_EQ(r.tel().sagittal_index, 3);
  r.v_des = 11 * kDt + 0.5 * kDt;  // within one step: reached exactly
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.tel().v_cmd_mps, r.v_des);
  r.v_des = 0.0;  // down at the same rate
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_NEAR(r.tel().v_cmd_mps, 10.5 * kDt, 1e-12);
  // No ramp: at once.
  Rig q;
  q.reset();
  ASSERT_EQ(q.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(q.tel().v_cmd_mps, 0.5);
}

// One controller configuration at every speed: the reach bound and the attitude priority
// are the same whatever the commanded speed, and each can be turned off.
TEST(GaitSpeed, TheReachBoundAndAttitudePriorityAtEverySpeed) {
  for (const double v : {0.0, 0.25, 0.56, 0.8, 1.1, 1.2}) {
    Rig r;
    r.v_des = v;
    r.lift_off();
    ASSERT_EQ(r.step(), Status::kOk);
    EXPECT_DOUBLE_EQ(r.planner.calls.back().state.max_step_ahead_of_com_m, r.cfg.max_step_ahead_of_com_m)
        << v;
    EXPECT_GT(r.planner.calls.back().state.max_step_ahead_of_com_m, 0.0) << v;
    EXPECT_DOUBLE_EQ(r.cmd.attitude_priority_scale, 1.0) << v;
  }
  Rig r;
  r.cfg.attitude_priority = false;
  r.cfg.max_step_ahead_of_com_m = 0.0;
  r.lift_off();
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.planner.calls.back().state.max_step_ahead_of_com_m, 0.0);
  EXPECT_DOUBLE_EQ(r.cmd.attitude_priority_scale, 0.0);
}

TEST(GaitFrames, HeadingFrameInGroundOut) {
  Rig r;
  const double yaw = 0.5 * M_PI;  // walking along +y of Ground
  r.e.heading_rad = yaw;
  r.e.com_W_m = mdl::Vec3(-0.02, 0.05, 0.9);  // 5 cm ahead of the feet, 2 cm toward the left foot
  r.e.p_W_foot_m = {mdl::Vec3(-0.1, 0.0, 0.0), mdl::Vec3(0.1, 0.0, 0.0)};  // left foot at -x (left of +y)
  r.e.comdot_W_mps = mdl::Vec3(0.0, 0.4, 0.0);
  r.reset();
  EXPECT_EQ(r.tel().stance, Side::kLeft);  // laterally nearer: 0.08 vs 0.12
  ASSERT_EQ(r.step(), Status::kOk);
  const CoordinatorInputs& in = r.planner.calls.back().state;
  EXPECT_NEAR(in.c_m[0], 0.05, 1e-12);   // forward
  EXPECT_NEAR(in.c_m[1], -0.08, 1e-12);  // right of the left foot
  EXPECT_NEAR(in.cdot_mps[0], 0.4, 1e-12);
  EXPECT_NEAR(in.cdot_mps[1], 0.0, 1e-12);
  EXPECT_GE(in.time_in_phase_s, 0.0);
  // Double-support command (0.25, -0.125) heading -> Ground.
  EXPECT_NEAR(r.cmd.cddot_x_des_mps2, 0.125, 1e-12);
  EXPECT_NEAR(r.cmd.cddot_y_des_mps2, 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(r.cmd.torso_yaw_des_rad, yaw);
  // Single support: the swing foot relative to the stance foot, the swing command back to Ground.
  r.t_s += 0.05;
  r.planner.dbl.transition_due = true;
  r.e.p_W_foot_m[1] = mdl::Vec3(0.1, -0.2, 0.03);
  r.e.v_W_foot_mps[1] = mdl::Vec3(0.0, 1.0, 0.2);
  ASSERT_EQ(r.step(), Status::kOk);
  ASSERT_EQ(r.tel().phase, Phase::kSingleSupport);
  const CoordinatorInputs& s = r.planner.calls.back().state;
  EXPECT_NEAR(s.p_swing_m[0], -0.2, 1e-12);
  EXPECT_NEAR(s.p_swing_m[1], -0.2, 1e-12);
  EXPECT_NEAR(s.p_swing_m[2], 0.03, 1e-12);
  EXPECT_NEAR(s.pdot_swing_mps[0], 1.0, 1e-12);
  EXPECT_NEAR(s.pdot_swing_mps[2], 0.2, 1e-12);
  EXPECT_LT(s.time_in_phase_s, 0.0) << "single support: the coordinator's time_in_phase_s stays unset";
  EXPECT_NEAR(r.cmd.pddot_swing_des_W_mps2.x(), -0.5, 1e-12);
  EXPECT_NEAR(r.cmd.pddot_swing_des_W_mps2.y(), 2.0, 1e-12);
  EXPECT_NEAR(r.cmd.pddot_swing_des_W_mps2.z(), -1.0, 1e-12);
}

// Overdue (the planner's touchdown due, or its held touchdown time passed) without contact:
// above the stance foot's height the seek is added to the plan's z; at or below it (the plan
// would hold the foot there) it replaces it.
TEST(GaitSwing, SeeksTheGroundOnceTouchdownIsOverdue) {
  Rig r;
  r.lift_off();
  r.e.p_W_foot_m[1].z() = 0.03;
  r.planner.single.transition_due = true;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.z(), -1.0 - r.cfg.seek_ground_mps2);
  r.e.p_W_foot_m[1].z() = r.e.p_W_foot_m[0].z();
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.z(), -r.cfg.seek_ground_mps2);
  r.planner.single.transition_due = false;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.z(), -1.0);
  // The planner holds its touchdown 10 ms ahead and then keeps re-planning it later
  // (never due): overdue once the held time has passed.
  r.planner.single.x_td_latched = true;
  r.planner.single.latched_t_td_s = r.t_s + 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.z(), -1.0);
  r.t_s += 0.01;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cmd.pddot_swing_des_W_mps2.z(), -r.cfg.seek_ground_mps2);
}

TEST(GaitSwing, TheLagPredictionAddsTheCommandsNotYetActing) {
  Rig r;
  r.cfg.swing_lag_s = 2 * kDt;
  r.lift_off();                       // the lift-off cycle's command: the first in this swing's history
  const mdl::Vec3 a(2.0, 0.5, -1.0);  // the planner's swing acceleration (heading = Ground)
  const mdl::Vec3 v(0.4, -0.1, 0.2);
  r.e.v_W_foot_mps[1] = v;
  r.e.p_W_foot_m[1] = mdl::Vec3(-0.2, -0.1, 0.03);
  auto seen = [&](int axis) {
    const CoordinatorInputs& in = r.planner.calls.back().state;
    return std::make_pair(in.p_swing_m[axis], in.pdot_swing_mps[axis]);
  };
  const mdl::Vec3 rel = r.e.p_W_foot_m[1] - r.e.p_W_foot_m[0];
  // One command issued (the newest, k = 1), the other cycle of the lag from before the swing (none).
  ASSERT_EQ(r.step(), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(seen(i).first, rel[i] + v[i] * 2 * kDt + a[i] * kDt * kDt * 0.5, 1e-12) << i;
    EXPECT_NEAR(seen(i).second, v[i] + a[i] * kDt, 1e-12) << i;
  }
  // Two: k = 1 and 2.
  ASSERT_EQ(r.step(), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(seen(i).first, rel[i] + v[i] * 2 * kDt + a[i] * kDt * kDt * 2.0, 1e-12) << i;
    EXPECT_NEAR(seen(i).second, v[i] + a[i] * 2 * kDt, 1e-12) << i;
  }
  // Off (0): the estimate as it is.
  Rig q;
  q.lift_off();
  q.e.v_W_foot_mps[1] = v;
  ASSERT_EQ(q.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(q.planner.calls.back().state.pdot_swing_mps[0], v[0]);
  EXPECT_DOUBLE_EQ(q.planner.calls.back().state.p_swing_m[2], 0.0);
}

TEST(GaitStop, RampsToZeroAndStopsInSlowDoubleSupport) {
  Rig r;
  r.reset();
  r.st.stop_requested = true;
  r.e.comdot_W_mps = mdl::Vec3(r.cfg.stop_speed_mps + 0.01, 0.0, 0.0);
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_DOUBLE_EQ(r.tel().v_cmd_mps, 0.0);
  EXPECT_FALSE(r.st.stopped) << "still too fast";
  r.e.comdot_W_mps = mdl::Vec3(0.0, r.cfg.stop_speed_mps - 0.01, 0.0);
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_TRUE(r.st.stopped);
  // Stopped: no lift-off, however due.
  r.t_s += 0.1;
  r.planner.dbl.transition_due = true;
  r.e.q[mdl::kQRightKnee] = 0.0;
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  // Not in single support.
  Rig s;
  s.lift_off();
  s.st.stop_requested = true;
  ASSERT_EQ(s.step(), Status::kOk);
  EXPECT_FALSE(s.st.stopped);
}

// The controlled stop (a fault that allows standing, or the operator's stop) asked for during
// a swing: the swing goes on to its touchdown at the zero-speed table, however slow the
// robot already is, and the robot stops in the double support after it.
TEST(GaitStop, AStopDuringASwingFinishesTheStep) {
  Rig r;
  r.lift_off();
  const int steps0 = r.tel().steps;
  r.st.stop_requested = true;
  r.e.comdot_W_mps = mdl::Vec3::Zero();  // slow: a stop would be complete in double support
  r.e.p_W_foot_m[1].z() = r.cfg.min_clearance_m + 0.02;
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(r.step(), Status::kOk);
    EXPECT_EQ(r.tel().phase, Phase::kSingleSupport) << "cycle " << k;
    EXPECT_TRUE(r.cmd.lift[1]) << "the swing foot is carried on";
    EXPECT_FALSE(r.st.stopped);
  }
  EXPECT_DOUBLE_EQ(r.tel().v_cmd_mps, 0.0);
  EXPECT_DOUBLE_EQ(r.planner.index_queries.back(), 0.0);  // the table for speed 0
  r.t_s += r.cfg.min_swing_s;
  r.e.p_W_foot_m[1].z() = 0.0;
  r.e.contact[1] = true;
  ASSERT_EQ(r.step(), Status::kOk);  // touchdown: the step is finished
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
  EXPECT_EQ(r.tel().steps, steps0 + 1);
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_TRUE(r.st.stopped);
  r.t_s += 0.2;
  r.planner.dbl.transition_due = true;  // no further lift-off
  ASSERT_EQ(r.step(), Status::kOk);
  EXPECT_EQ(r.tel().phase, Phase::kDoubleSupport);
}

TEST(Gait, AStepAllocatesNothing) {
  Rig r;
  r.reset();
  r.planner.calls.reserve(64);
  r.planner.changes.reserve(64);
  r.planner.index_queries.reserve(64);
  r.t_s += 0.05;
  r.planner.dbl.transition_due = true;
  stride::test::AllocGuard guard;
  for (int i = 0; i < 20; ++i) (void)r.step();
  EXPECT_EQ(guard.allocations(), 0u);
}

// The real ICS coordinator behind the seam, on synthetic tables: its outputs are
// what the gait passes on, unchanged, and the x_td latch is the coordinator's.
class Recording final : public StepPlanner {
 public:
  explicit Recording(StepPlanner& inner) : inner_(inner) {}
  Status plan(const StepPlanInputs& in, CoordinatorOutputs& out) noexcept override {
    last = in;
    const Status s = inner_.plan(in, out);
    planned = out;
    return s;
  }
  bool ready() const noexcept override { return inner_.ready(); }
  int sagittal_index_for(double v) const noexcept override { return inner_.sagittal_index_for(v); }
  StepPlanInputs last{};
  CoordinatorOutputs planned{};

 private:
  StepPlanner& inner_;
};

TEST(GaitIcsPlanner, TheCoordinatorsOutputsAreFinal) {
  stride::test::Bundle b = stride::test::make_synthetic_bundle(7);
  auto c = std::make_unique<policy::Coordinator>();
  ASSERT_EQ(policy::Coordinator::build(b.tables, policy::CoordinatorConfig{}, c.get()), Status::kOk);
  auto ics = std::make_unique<IcsPlanner>(c.get());
  ASSERT_TRUE(ics->ready());
  EXPECT_FALSE(IcsPlanner(nullptr).ready());
  Recording rec(*ics);
  EXPECT_EQ(rec.sagittal_index_for(0.6), c->sagittal_index_for(0.6));

  GaitConfig cfg;
  // The synthetic tables' t_td* stays near 0.33 s over this swing (the CoM does not
  // follow them): a latch threshold just below the first plans' latches mid-swing.
  cfg.latch_touchdown_x_s = 0.34;
  GaitState st;
  auto ws = std::make_unique<GaitWorkspace>();
  Estimate e = standing();
  e.comdot_W_mps = mdl::Vec3(0.4, 0.0, 0.0);
  gait_reset(e, 0.0, st);
  // Single support on the left foot, the right foot mid-swing.
  st.telemetry.phase = Phase::kSingleSupport;
  st.phase_start_s = 0.0;
  st.max_swing_height_m = 0.05;
  e.contact = {true, false};
  e.p_W_foot_m[1] = mdl::Vec3(-0.05, -0.1, 0.05);
  e.v_W_foot_mps[1] = mdl::Vec3(1.0, 0.0, 0.0);
  auto ref_ws = std::make_unique<policy::CoordinatorWorkspace>();
  auto ref = std::make_unique<CoordinatorOutputs>();
  bool saw_latch = false;
  int unlatched = 0;
  double t = 0.2;
  for (int i = 0; i < 400 && st.telemetry.phase == Phase::kSingleSupport; ++i, t += kDt) {
    LowLevelCommand cmd;
    ASSERT_EQ(gait_step(cfg, e, GaitInputs{t, kDt, 0.6}, rec, st, *ws, cmd), Status::kOk);
    // The gait's plan is the coordinator's own result for the inputs it gave.
    const Status s = c->step(rec.last.state, *ref_ws, *ref);
    ASSERT_TRUE(s == Status::kOk || s == Status::kOutOfRange);
    const CoordinatorOutputs& out = st.telemetry.out;
    ASSERT_EQ(
        std::memcmp(out.pddot_swing_des_mps2, ref->pddot_swing_des_mps2, sizeof ref->pddot_swing_des_mps2),
        0);
    ASSERT_EQ(std::memcmp(out.cddot_des_mps2, ref->cddot_des_mps2, sizeof ref->cddot_des_mps2), 0);
    ASSERT_EQ(out.x_td_m, ref->x_td_m);
    ASSERT_EQ(out.t_decision_s, ref->t_decision_s);
    ASSERT_EQ(out.x_td_latched, ref->x_td_latched);
    EXPECT_EQ(cmd.pddot_swing_des_W_mps2.x(), out.pddot_swing_des_mps2[0]);
    if (out.x_td_latched) {
      // Held: x_td is the first latched cycle's, and the swing x goes to it on the
      // terminal controller over max(held time left, t_td*).
      if (!saw_latch) {
        EXPECT_LT(rec.planned.t_decision_s, cfg.latch_touchdown_x_s);
        EXPECT_FALSE(rec.last.state.latched_x_td_valid);
      } else {
        EXPECT_TRUE(rec.last.state.latched_x_td_valid);
        EXPECT_EQ(out.x_td_m, rec.last.state.latched_x_td_m);
      }
      saw_latch = true;
      const double T = std::max(out.latched_t_td_s - t, out.t_decision_s);
      const float a =
          c->terminal_accel(0, static_cast<float>(rec.last.state.p_swing_m[0] - out.x_td_m),
                            static_cast<float>(rec.last.state.pdot_swing_mps[0]), static_cast<float>(T));
      EXPECT_EQ(out.pddot_swing_des_mps2[0], static_cast<double>(a));
    } else if (st.telemetry.phase == Phase::kSingleSupport) {
      EXPECT_FALSE(saw_latch) << "the latch let go within the swing";
      ++unlatched;
    }
    // The swing foot follows the command (an ideal point foot) and lands when its
    // height returns to the ground.
    for (int a = 0; a < 3; ++a) {
      const double acc = a < 2 ? (a == 0 ? cmd.pddot_swing_des_W_mps2.x() : cmd.pddot_swing_des_W_mps2.y())
                               : cmd.pddot_swing_des_W_mps2.z();
      e.p_W_foot_m[1][a] += kDt * e.v_W_foot_mps[1][a] + 0.5 * kDt * kDt * acc;
      e.v_W_foot_mps[1][a] += kDt * acc;
    }
    if (e.p_W_foot_m[1].z() <= 0.0) {
      e.p_W_foot_m[1].z() = 0.0;
      e.contact[1] = true;
    }
    e.com_W_m.x() += kDt * e.comdot_W_mps.x();
  }
  EXPECT_TRUE(saw_latch) << "the swing ended before the latch";
  EXPECT_GT(unlatched, 10) << "latched from the first cycle";
  EXPECT_EQ(st.telemetry.phase, Phase::kDoubleSupport) << "no touchdown";
  EXPECT_EQ(st.telemetry.steps, 1);
}

// The DCM planner behind the seam: the gait sends it the latch and the reach bound
// (requests), it ignores them (its plan is the same as a twin's that never saw them)
// and never reports a held place, so the gait holds none.
class DcmTwin final : public StepPlanner {
 public:
  Status plan(const StepPlanInputs& in, CoordinatorOutputs& out) noexcept override {
    last = in;
    StepPlanInputs bare = in;
    bare.state.max_step_ahead_of_com_m = 0.0;
    bare.state.latch_x_td_below_s = 0.0;
    bare.state.latched_x_td_valid = false;
    bare.state.latched_x_td_m = 0.0;
    bare.state.latched_t_td_s = 0.0;
    bare.state.now_s = 0.0;
    const Status s = planner.plan(in, out);
    const Status st = twin.plan(bare, twin_out);
    same = same && s == st &&
           std::memcmp(&out.cddot_des_mps2, &twin_out.cddot_des_mps2, sizeof out.cddot_des_mps2) == 0 &&
           std::memcmp(&out.pddot_swing_des_mps2, &twin_out.pddot_swing_des_mps2,
                       sizeof out.pddot_swing_des_mps2) == 0 &&
           out.x_td_m == twin_out.x_td_m && out.y_td_m == twin_out.y_td_m &&
           out.t_decision_s == twin_out.t_decision_s && out.transition_due == twin_out.transition_due;
    return s;
  }
  void on_phase_change(Phase p, Side side) noexcept override {
    planner.on_phase_change(p, side);
    twin.on_phase_change(p, side);
  }
  stride::core::dcm::DcmPlanner planner, twin;
  StepPlanInputs last{};
  CoordinatorOutputs twin_out{};
  bool same = true;
};

TEST(GaitDcmPlanner, IgnoresTheLatchAndReachBound) {
  DcmTwin dcm;
  ASSERT_TRUE(dcm.planner.ready());
  GaitConfig cfg;
  cfg.latch_touchdown_x_s = 0.2;
  cfg.max_step_ahead_of_com_m = 0.01;
  GaitState st;
  auto ws = std::make_unique<GaitWorkspace>();
  Estimate e = standing();
  e.comdot_W_mps = mdl::Vec3(0.4, 0.0, 0.0);
  gait_reset(e, 0.0, st);
  st.telemetry.phase = Phase::kSingleSupport;
  st.phase_start_s = 0.0;
  st.max_swing_height_m = 0.05;
  e.contact = {true, false};
  e.p_W_foot_m[1] = mdl::Vec3(-0.05, -0.1, 0.05);
  e.v_W_foot_mps[1] = mdl::Vec3(1.0, 0.0, 0.0);
  int single_cycles = 0, latch_requests = 0;
  double t = 0.05;
  for (int i = 0; i < 400 && st.telemetry.phase == Phase::kSingleSupport; ++i, t += kDt) {
    LowLevelCommand cmd;
    ASSERT_EQ(gait_step(cfg, e, GaitInputs{t, kDt, 0.5}, dcm, st, *ws, cmd), Status::kOk);
    if (dcm.last.state.phase == Phase::kSingleSupport) {
      ++single_cycles;
      EXPECT_DOUBLE_EQ(dcm.last.state.max_step_ahead_of_com_m, cfg.max_step_ahead_of_com_m);
      if (dcm.last.state.latch_x_td_below_s == cfg.latch_touchdown_x_s) ++latch_requests;
    }
    EXPECT_FALSE(st.telemetry.out.x_td_latched);
    EXPECT_FALSE(st.x_td_latched);
    EXPECT_FALSE(dcm.last.state.latched_x_td_valid);
    for (int a = 0; a < 3; ++a) {
      const double acc = a == 0 ? cmd.pddot_swing_des_W_mps2.x()
                                : (a == 1 ? cmd.pddot_swing_des_W_mps2.y() : cmd.pddot_swing_des_W_mps2.z());
      e.p_W_foot_m[1][a] += kDt * e.v_W_foot_mps[1][a] + 0.5 * kDt * kDt * acc;
      e.v_W_foot_mps[1][a] += kDt * acc;
    }
    if (e.p_W_foot_m[1].z() <= 0.0) {
      e.p_W_foot_m[1].z() = 0.0;
      e.contact[1] = true;
    }
    e.com_W_m.x() += kDt * e.comdot_W_mps.x();
  }
  EXPECT_TRUE(dcm.same) << "the latch or the reach bound changed the DCM plan";
  EXPECT_GT(single_cycles, 40);
  EXPECT_EQ(latch_requests, single_cycles);
  EXPECT_EQ(st.telemetry.phase, Phase::kDoubleSupport) << "no touchdown";
  EXPECT_EQ(st.telemetry.steps, 1);
}

}  // namespace
