// State estimator on synthetic measurements from the model: pose and speeds
// recovered exactly from a pinned stance foot, the ICS frame and its coronal
// mirror, the contact/stance/phase logic with hysteresis and timing, bad
// inputs, zero heap; the optional refinements (debounced contact, slip
// rejection in the IMU fusion, tilt-bias estimate, joint-velocity filter).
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
  t.q[0] = qt.w();
  t.q[1] = qt.x();
  t.q[2] = qt.y();
  t.q[3] = qt.z();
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
  // Specific force of a torso that does not accelerate, at the torso origin.
  const Vec3 f_T = t.d.R_WB[kBodyTorso].transpose() * Vec3(0, 0, 9.81);
  m.acc_T_mps2 = {f_T.x(), f_T.y(), f_T.z()};
  return m;
}

// All refinements on; the IMU at the torso origin (as measure() puts it).
EstimatorConfig all_on() {
  EstimatorConfig c;
  c.debounce_contact = true;
  c.filter_joint_vel = true;
  c.fuse_imu = true;
  c.estimate_tilt_bias = true;
  c.p_T_imu_m = {0, 0, 0};
  return c;
}

// A still standing pose: level torso 0.85 m up, knees bent, all speeds zero.
Truth standing(const Model& model) {
  Truth t;
  t.q.setZero();
  t.q[0] = 1.0;
  t.q[kQTorsoPos + 2] = 0.85;
  t.q[kQLeftKnee] = 0.4;
  t.q[kQRightKnee] = 0.4;
  t.u.setZero();
  forward_kinematics(model, t.q, t.u, t.d);
  return t;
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

// The filtered foot load: starts at the reading, follows a step with the
// configured time constant, and ignores nothing else (the estimate of q is
// the same as with the raw readings).
TEST(Estimator, FilteredFootLoadFollowsAStepWithItsTimeConstant) {
  Model model;
  std::mt19937_64 rng(8);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  EstimatorConfig cfg;
  cfg.fz_filter_tau_s = 0.01;
  StateEstimator est(model, cfg);
  const double dt = 0.0025;
  double time = 0;
  ASSERT_EQ(est.reset(measure(t, 400, 380, time)), Status::kOk);
  EXPECT_DOUBLE_EQ(est.estimate().fz_filt_N[0], 400.0);
  EXPECT_DOUBLE_EQ(est.estimate().fz_filt_N[1], 380.0);
  // Left steps to 700 N for one time constant (4 periods): 1 - 1/e of the step.
  for (int i = 0; i < 4; ++i) ASSERT_EQ(est.update(measure(t, 700, 380, time += dt)), Status::kOk);
  EXPECT_NEAR(est.estimate().fz_filt_N[0], 400.0 + 300.0 * (1.0 - std::exp(-1.0)), 1e-9);
  EXPECT_NEAR(est.estimate().fz_filt_N[1], 380.0, 1e-9);
  // tau 0: the reading itself.
  cfg.fz_filter_tau_s = 0.0;
  StateEstimator raw(model, cfg);
  ASSERT_EQ(raw.reset(measure(t, 400, 380, 0.0)), Status::kOk);
  ASSERT_EQ(raw.update(measure(t, 650, 90, dt)), Status::kOk);
  EXPECT_DOUBLE_EQ(raw.estimate().fz_filt_N[0], 650.0);
  EXPECT_DOUBLE_EQ(raw.estimate().fz_filt_N[1], 90.0);
  EXPECT_NEAR((raw.estimate().q - est.estimate().q).norm(), 0.0, 1e-12);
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

// The touchdown force toggles across both thresholds 4 times in 20 ms (impact
// bounce): one contact transition with the debounce, several without.
TEST(Estimator, TouchdownChatterGivesOneTransition) {
  Model model;
  const Truth t = standing(model);
  const std::array<double, 8> bounce{300, 10, 280, 5, 320, 0, 350, 15};  // 2.5 ms apart
  for (bool debounce : {false, true}) {
    EstimatorConfig c;
    c.debounce_contact = debounce;
    StateEstimator est(model, c);
    double time = 0.0;
    ASSERT_EQ(est.reset(measure(t, 780, 0, time)), Status::kOk);
    ASSERT_EQ(est.estimate().phase, Phase::kSingleSupport);
    for (double fz : bounce) ASSERT_EQ(est.update(measure(t, 500, fz, time += 0.0025)), Status::kOk);
    for (int i = 0; i < 20; ++i) ASSERT_EQ(est.update(measure(t, 400, 400, time += 0.0025)), Status::kOk);
    EXPECT_EQ(est.estimate().phase, Phase::kDoubleSupport);
    EXPECT_EQ(est.estimate().stance, Side::kRight);
    if (debounce) {
      EXPECT_EQ(est.estimate().transitions, 1);
      EXPECT_NEAR(est.estimate().t_since_transition_s, 27 * 0.0025, 1e-9);  // at the first 300 N sample
    } else {
      EXPECT_GT(est.estimate().transitions, 4);
    }
  }
  // Lift-off waits for contact_off_hold_s below contact_off_N (10 ms = 4 samples).
  StateEstimator est(model, all_on());
  double time = 0.0;
  ASSERT_EQ(est.reset(measure(t, 400, 400, time)), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(est.update(measure(t, 780, 5, time += 0.0025)), Status::kOk);
    EXPECT_EQ(est.estimate().phase, Phase::kDoubleSupport);
  }
  ASSERT_EQ(est.update(measure(t, 780, 5, time += 0.0025)), Status::kOk);
  EXPECT_EQ(est.estimate().phase, Phase::kSingleSupport);
  EXPECT_EQ(est.estimate().stance, Side::kLeft);
  // Force noise below contact_on_N in swing never touches down.
  for (int i = 0; i < 200; ++i) {
    ASSERT_EQ(est.update(measure(t, 780, (i % 2) ? 55.0 : 5.0, time += 0.0025)), Status::kOk);
    EXPECT_EQ(est.estimate().phase, Phase::kSingleSupport);
  }
}

// Double support; the torso stands still and so does the right foot, while
// the left foot slides (its leg's joints move). The fusion drops the left
// foot and keeps the torso still; averaging both feet (the default) does not.
TEST(Estimator, SlippingStanceFootIsDropped) {
  Model model;
  Truth t = standing(model);
  VecU u_joints = VecU::Zero();
  u_joints[kULeftHip + 1] = 0.6;  // hip pitch: the foot slides, about 0.5 m/s
  u_joints[kULeftKnee] = -0.3;
  for (bool fused : {false, true}) {
    Truth tt = t;
    StateEstimator est(model, fused ? all_on() : EstimatorConfig{});
    double time = 0.0;
    ASSERT_EQ(est.reset(measure(tt, 400, 400, time)), Status::kOk);
    const Vec3 p0 = est.estimate().p_W_torso_m;
    double v_err_max = 0.0;
    for (int k = 0; k < 40; ++k) {
      tt.u = u_joints;
      tt.q.segment<kNumLegJoints>(kQLeftHip) += 0.0025 * tt.u.segment<kNumLegJoints>(kULeftHip);
      forward_kinematics(model, tt.q, tt.u, tt.d);
      ASSERT_GT(tt.d.v_W_foot_mps[0].norm(), 0.3);
      ASSERT_LT(tt.d.v_W_foot_mps[1].norm(), 1e-12);
      ASSERT_EQ(est.update(measure(tt, 400, 400, time += 0.0025)), Status::kOk);
      v_err_max = std::max(v_err_max, est.estimate().v_W_torso_mps.norm());
      if (fused && k > 0) {
        EXPECT_LT(est.estimate().contact_weight[0], 0.05) << k;
        EXPECT_GT(est.estimate().contact_weight[1], 0.99) << k;
      }
    }
    std::printf("slip: torso speed error, %s: %.3f m/s\n", fused ? "fused" : "default", v_err_max);
    if (fused) {
      EXPECT_LT(v_err_max, 0.03);
      EXPECT_LT((est.estimate().p_W_torso_m - p0).norm(), 0.005);  // the torso has not moved
    } else {
      EXPECT_GT(v_err_max, 0.15);
    }
  }
}

// A 1 degree world-frame AHRS tilt bias, standing still with accelerometer
// and gyro noise: estimated within 0.1 degree, and the attitude used is
// corrected by it. Not estimated while the torso turns.
TEST(Estimator, TiltBiasEstimatedWhileStandingStill) {
  Model model;
  const Truth t = standing(model);
  constexpr double kDeg = M_PI / 180.0;
  const Vec3 bias_W(0.6 * kDeg, -0.8 * kDeg, 0.0);  // 1 degree about a horizontal axis
  const Eigen::Quaterniond B(Eigen::AngleAxisd(bias_W.norm(), bias_W.normalized()));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0, 1);
  for (double turn_radps : {0.0, 0.2}) {
    StateEstimator est(model, all_on());
    double time = 0.0;
    auto sample = [&](double time_s) {
      Measurements m = measure(t, 390, 390, time_s);
      const Eigen::Quaterniond q_rep = B * Eigen::Quaterniond(t.q[0], t.q[1], t.q[2], t.q[3]);
      m.quat_WT = {q_rep.w(), q_rep.x(), q_rep.y(), q_rep.z()};
      for (auto& a : m.acc_T_mps2) a += 0.02 * n01(rng);
      for (auto& w : m.omega_T_radps) w += 0.002 * n01(rng);
      m.omega_T_radps[2] += turn_radps;
      return m;
    };
    ASSERT_EQ(est.reset(sample(time)), Status::kOk);
    for (int k = 0; k < 2400; ++k) ASSERT_EQ(est.update(sample(time += 0.0025)), Status::kOk);  // 6 s
    const Estimate& e = est.estimate();
    if (turn_radps == 0.0) {
      const double err = (e.tilt_bias_W_rad - bias_W).norm();
      std::printf("tilt bias 1 deg: estimated %.4f deg, error %.4f deg\n", e.tilt_bias_W_rad.norm() / kDeg,
                  err / kDeg);
      EXPECT_LT(err, 0.1 * kDeg);
      const double att_err = Eigen::AngleAxisd(Mat3(e.R_WT * t.d.R_WB[kBodyTorso].transpose())).angle();
      EXPECT_LT(att_err, 0.1 * kDeg);
      // reset() keeps it; set_tilt_bias() hands it to another instance.
      ASSERT_EQ(est.reset(sample(time += 0.0025)), Status::kOk);
      EXPECT_EQ(est.estimate().tilt_bias_W_rad, e.tilt_bias_W_rad);
      StateEstimator other(model, all_on());
      other.set_tilt_bias(e.tilt_bias_W_rad);
      ASSERT_EQ(other.reset(sample(time += 0.0025)), Status::kOk);
      EXPECT_LT(Eigen::AngleAxisd(Mat3(other.estimate().R_WT * t.d.R_WB[kBodyTorso].transpose())).angle(),
                0.1 * kDeg);
    } else {
      EXPECT_EQ(e.tilt_bias_W_rad.norm(), 0.0);
    }
  }
  // Bounded: a 10 degree error is clipped at tilt_bias_max_rad.
  StateEstimator est(model, all_on());
  const Eigen::Quaterniond B10(Eigen::AngleAxisd(10 * kDeg, Vec3::UnitX()));
  double time = 0.0;
  auto sample10 = [&](double time_s) {
    Measurements m = measure(t, 390, 390, time_s);
    const Eigen::Quaterniond q_rep = B10 * Eigen::Quaterniond(t.q[0], t.q[1], t.q[2], t.q[3]);
    m.quat_WT = {q_rep.w(), q_rep.x(), q_rep.y(), q_rep.z()};
    return m;
  };
  ASSERT_EQ(est.reset(sample10(time)), Status::kOk);
  for (int k = 0; k < 800; ++k) ASSERT_EQ(est.update(sample10(time += 0.0025)), Status::kOk);
  EXPECT_NEAR(est.estimate().tilt_bias_W_rad.norm(), EstimatorConfig{}.tilt_bias_max_rad, 1e-12);
}

// Joint velocities with white noise of 0.04 rad/s on a 2 Hz, 0.3 rad swing of
// every joint: the filter attenuates the noise (the filtered velocity with
// noise vs without) by at least 3 (RMS), with a lag below 4 ms.
TEST(Estimator, JointVelocityNoiseIsAttenuated) {
  Model model;
  const Truth t0 = standing(model);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> n01(0, 1);
  const double w = 2.0 * M_PI * 2.0, A = 0.3, dt = 0.0025, sigma = 0.04;
  EstimatorConfig c;
  c.filter_joint_vel = true;
  StateEstimator clean(model, c), noisy(model, c);
  double sn = 0.0, so = 0.0, ea = 0.0, aa = 0.0;
  for (int k = 0; k <= 4000; ++k) {
    const double time = k * dt;
    Truth t = t0;
    for (int i = 0; i < kNumLegJoints; ++i) {
      t.q[kQLeftHip + i] += A * std::sin(w * time + i);
      t.u[kULeftHip + i] = A * w * std::cos(w * time + i);
    }
    forward_kinematics(model, t.q, t.u, t.d);
    const Measurements m = measure(t, 390, 390, time);
    Measurements mn = m;
    for (int i = 0; i < kNumLegJoints; ++i)
      mn.joint_vel_radps[static_cast<std::size_t>(i)] += sigma * n01(rng);
    ASSERT_EQ(k == 0 ? clean.reset(m) : clean.update(m), Status::kOk);
    ASSERT_EQ(k == 0 ? noisy.reset(mn) : noisy.update(mn), Status::kOk);
    if (k < 400) continue;  // settle 1 s
    for (int i = 0; i < kNumLegJoints; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const double e = clean.estimate().u[kULeftHip + i] - t.u[kULeftHip + i];
      const double acc = -A * w * w * std::sin(w * time + i);
      const double n_in = mn.joint_vel_radps[ii] - m.joint_vel_radps[ii];
      const double n_out = noisy.estimate().u[kULeftHip + i] - clean.estimate().u[kULeftHip + i];
      sn += n_in * n_in;
      so += n_out * n_out;
      ea += e * acc;
      aa += acc * acc;
    }
  }
  const double lag_s = -ea / aa;  // e = v_filtered - v ~ -lag * acceleration
  const double factor = std::sqrt(sn / so);
  std::printf("joint filter: lag %.2f ms (2 Hz); velocity noise attenuated by %.2f (RMS)\n", lag_s * 1e3,
              factor);
  EXPECT_GT(lag_s, 0.0);
  EXPECT_LT(lag_s, 0.004);
  EXPECT_GT(factor, 3.0);
}

TEST(Estimator, NoHeap) {
  Model model;
  std::mt19937_64 rng(8);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  StateEstimator est(model);
  ASSERT_EQ(est.reset(measure(t, 400, 400, 0)), Status::kOk);
  stride::test::AllocGuard guard;
  int ok = 0;
  for (int i = 1; i <= 1000; ++i)
    ok += est.update(measure(t, 400, (i / 50) % 2 ? 0 : 400, 0.0025 * i)) == Status::kOk;
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(ok, 1000);
}

TEST(Estimator, NoHeapWithAllRefinements) {
  Model model;
  std::mt19937_64 rng(8);
  const Truth t = make_truth(rng, model, Side::kLeft, 0, 0);
  StateEstimator est(model, all_on());
  ASSERT_EQ(est.reset(measure(t, 400, 400, 0)), Status::kOk);
  stride::test::AllocGuard guard;
  int ok = 0;
  for (int i = 1; i <= 1000; ++i)
    ok += est.update(measure(t, 400, (i / 50) % 2 ? 0 : 400, 0.0025 * i)) == Status::kOk;
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(ok, 1000);
  Measurements m = measure(t, 400, 400, 3.0);
  m.acc_T_mps2[1] = NAN;
  EXPECT_EQ(est.update(m), Status::kNonFinite);
}

}  // namespace
