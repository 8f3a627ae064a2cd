// State estimator on synthetic measurements from the model: pose and speeds
// recovered exactly from a pinned stance foot, the ICS frame and its coronal
// mirror, the contact/stance/phase logic with hysteresis and timing, bad
// inputs, zero heap.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "alloc_guard.h"
#include "stride/core/estimation/state_estimator.h"

namespace {

using namespace stride::core;
using namespace stride::core::model;
using namespace stride::core::estimation;

struct Truth {
  VecQ q;
  VecU u;
  Data d;
};

// A random pose whose `stance` foot is at (x, y, 0) and stands still.
Truth make_truth(std::mt19937_64& rng, const Model& model, Side stance, double x, double y) {
  std::normal_distribution<double> n01(0, 1);
  Truth t;
  t.q.setZero();
  const Eigen::Quaterniond qt(Eigen::AngleAxisd(0.3 * n01(rng), Vec3::UnitZ()) *
                              Eigen::AngleAxisd(0.1 * n01(rng), Vec3::UnitY()) *
                              Eigen::AngleAxisd(0.1 * n01(rng), Vec3::UnitX()));
  t.q[0] = qt.w(); t.q[1] = qt.x(); t.q[2] = qt.y(); t.q[3] = qt.z();
  for (int i = 0; i < kNumLegJoints; ++i) t.q[kQLeftHip + i] = 0.3 * n01(rng);
  t.q[kQLeftKnee] = 0.5 + 0.2 * n01(rng);
  t.q[kQRightKnee] = 0.5 + 0.2 * n01(rng);
  t.u.setZero();
  for (int i = 0; i < 3; ++i) t.u[i] = 0.3 * n01(rng);
  for (int i = kUFirstJoint; i < kNu; ++i) t.u[i] = 0.5 * n01(rng);
  forward_kinematics(model, t.q, t.u, t.d);
  const auto st = static_cast<std::size_t>(side_index(stance));
  t.q.segment<3>(kQTorsoPos) = Vec3(x, y, 0) - t.d.p_W_foot_m[st];
  t.u.segment<3>(kUTorsoLinVel) = -t.d.v_W_foot_mps[st];
  forward_kinematics(model, t.q, t.u, t.d);
  return t;
}

Measurements measure(const Truth& t, double fz_left, double fz_right, double time) {
  Measurements m;
  m.t_s = time;
  for (int i = 0; i < kNumLegJoints; ++i) {
    m.joint_pos_rad[static_cast<std::size_t>(i)] = t.q[kQLeftHip + i];
    m.joint_vel_radps[static_cast<std::size_t>(i)] = t.u[kULeftHip + i];
  }
  m.quat_WT = {t.q[0], t.q[1], t.q[2], t.q[3]};
  const Vec3 w_T = t.d.R_WB[kBodyTorso].transpose() * t.u.head<3>();
  m.omega_T_radps = {w_T.x(), w_T.y(), w_T.z()};
  m.foot_force_W_N[0] = {0, 0, fz_left};
  m.foot_force_W_N[1] = {0, 0, fz_right};
  return m;
}

TEST(Estimator, RecoversPoseAndSpeedsFromThePinnedStanceFoot) {
  Model model;
  std::mt19937_64 rng(5);
  for (int n = 0; n < 200; ++n) {
    const Side stance = (n % 2) ? Side::kRight : Side::kLeft;
    const Truth t = make_truth(rng, model, stance, 0.3, -0.2);
    StateEstimator est(model);
    const double fzl = stance == Side::kLeft ? 700 : 0, fzr = 700 - fzl;
    ASSERT_EQ(est.reset(measure(t, fzl, fzr, 0.0), t.q[kQTorsoPos], t.q[kQTorsoPos + 1]), Status::kOk);
    ASSERT_EQ(est.update(measure(t, fzl, fzr, 0.0025)), Status::kOk);
    const Estimate& e = est.estimate();
    EXPECT_EQ(e.stance, stance);
    EXPECT_EQ(e.phase, Phase::kSingleSupport);
    EXPECT_LT((e.q - t.d.q).norm(), 1e-12);
    EXPECT_LT((e.u - t.u).norm(), 1e-12);
    EXPECT_LT((e.com_W_m - t.d.com_W_m).norm(), 1e-12);
    // ICS: origin at the stance foot, heading = torso yaw, coronal mirror.
    const double yaw = yaw_of(t.d.R_WB[kBodyTorso]);
    const Eigen::Matrix3d Rh = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    const auto st = static_cast<std::size_t>(side_index(stance));
    Vec3 c_h = Rh.transpose() * (t.d.com_W_m - t.d.p_W_foot_m[st]);
    Vec3 sw_h = Rh.transpose() * (t.d.p_W_foot_m[1 - st] - t.d.p_W_foot_m[st]);
    const double mirror = stance == Side::kLeft ? -1.0 : 1.0;
    EXPECT_DOUBLE_EQ(e.mirror, mirror);
    c_h.y() *= mirror;
    sw_h.y() *= mirror;
    EXPECT_LT((e.c_ics_m - c_h).norm(), 1e-12);
    EXPECT_LT((e.p_ics_swing_m - sw_h).norm(), 1e-12);
    EXPECT_LT(e.cdot_ics_mps.norm() - (Rh.transpose() * t.d.comdot_W_mps).norm(), 1e-12);
  }
}

TEST(Estimator, MirrorMakesPlusYPointToTheSwingSide) {
  Model model;
  VecQ q = VecQ::Zero();
  q[0] = 1.0;
  q[kQTorsoPos + 2] = 0.9;
  Truth t;
  t.q = q;
  t.u.setZero();
  forward_kinematics(model, q, t.u, t.d);
  for (Side stance : {Side::kLeft, Side::kRight}) {
    StateEstimator est(model);
    const double fzl = stance == Side::kLeft ? 700 : 0;
    ASSERT_EQ(est.reset(measure(t, fzl, 700 - fzl, 0.0)), Status::kOk);
    EXPECT_NEAR(est.estimate().p_ics_swing_m.y(), 0.2, 1e-12);  // hips 0.2 m apart, feet under them
    EXPECT_NEAR(est.estimate().c_ics_m.y(), 0.1, 1e-12);
  }
}

TEST(Estimator, ContactStancePhaseAndTiming) {
  Model model;
  std::mt19937_64 rng(6);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  StateEstimator est(model);
  const double dt = 0.0025;
  double time = 0;
  ASSERT_EQ(est.reset(measure(t, 400, 380, time)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kDoubleSupport);
  EXPECT_EQ(est.estimate().stance, Side::kLeft);  // the more loaded foot
  // Right foot unloads: stays in contact until below contact_off_N (25 N).
  for (double fzr : {200.0, 60.0, 30.0, 26.0}) {
    ASSERT_EQ(est.update(measure(t, 750, fzr, time += dt)), Status::kOk);
    EXPECT_EQ(est.estimate().phase, Phase::kDoubleSupport);
  }
  ASSERT_EQ(est.update(measure(t, 780, 10, time += dt)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kSingleSupport);
  EXPECT_EQ(est.estimate().stance, Side::kLeft);
  const double t_liftoff = time;
  // Noise between the thresholds does not touch down.
  for (int i = 0; i < 40; ++i) {
    ASSERT_EQ(est.update(measure(t, 780, (i % 2) ? 55.0 : 5.0, time += dt)), Status::kOk);
    EXPECT_EQ(est.estimate().phase, Phase::kSingleSupport);
  }
  EXPECT_NEAR(est.estimate().t_since_transition_s, time - t_liftoff, 1e-12);
  // Touchdown of the right foot: double support, stance = right (touched last).
  ASSERT_EQ(est.update(measure(t, 700, 80, time += dt)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kDoubleSupport);
  EXPECT_EQ(est.estimate().stance, Side::kRight);
  EXPECT_DOUBLE_EQ(est.estimate().t_since_transition_s, 0.0);
  EXPECT_DOUBLE_EQ(est.estimate().mirror, 1.0);
  // Left lifts: single support on the right.
  ASSERT_EQ(est.update(measure(t, 0, 780, time += dt)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kSingleSupport);
  EXPECT_EQ(est.estimate().stance, Side::kRight);
  EXPECT_EQ(est.estimate().transitions, 3);
  // Flight.
  ASSERT_EQ(est.update(measure(t, 0, 0, time += dt)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kFlight);
}

TEST(Estimator, BadInputs) {
  Model model;
  std::mt19937_64 rng(7);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  StateEstimator est(model);
  EXPECT_EQ(est.update(measure(t, 400, 400, 0)), Status::kNotReady);
  ASSERT_EQ(est.reset(measure(t, 400, 400, 0)), Status::kOk);
  const VecQ q_before = est.estimate().q;
  Measurements m = measure(t, 400, 400, 0.0025);
  m.joint_pos_rad[3] = NAN;
  EXPECT_EQ(est.update(m), Status::kNonFinite);
  m = measure(t, 400, 400, 0.0025);
  m.quat_WT = {0, 0, 0, 0};
  EXPECT_EQ(est.update(m), Status::kNonFinite);
  EXPECT_EQ(est.estimate().q, q_before);
}

TEST(Estimator, NoHeap) {
  Model model;
  std::mt19937_64 rng(8);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  StateEstimator est(model);
  ASSERT_EQ(est.reset(measure(t, 400, 400, 0)), Status::kOk);
  stride::test::AllocGuard guard;
  int ok = 0;
  for (int i = 1; i <= 1000; ++i) ok += est.update(measure(t, 400, (i / 50) % 2 ? 0 : 400, 0.0025 * i)) == Status::kOk;
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(ok, 1000);
}

}  // namespace
