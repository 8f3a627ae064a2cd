// The state estimator against the simulator's ground truth through a weight
// shift, a lift-off of the right foot, a held single support on the left foot
// and a touchdown, with the low-level controller in the loop (simhost's world,
// in process). Asserts the phase/stance sequence and the ICS error bounds;
// and, on sensors with noise and bias (added here, seeded), the CoM velocity
// error of the estimator with its refinements on against the one without.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/simhost/world.h"

namespace {

using namespace stride::core;
using namespace stride::core::model;
using estimation::Phase;

// Error bounds asserted (whole run, every 2.5 ms cycle).
constexpr double kComIcsErr_m = 0.006;      ///< CoM relative to the stance foot
constexpr double kComIcsVelErr_mps = 0.04;  ///< its velocity
constexpr double kSwingIcsErr_m = 0.006;    ///< swing foot relative to the stance foot
constexpr double kSwingIcsVelErr_mps = 0.04;
constexpr double kTorsoPosErr_m = 0.01;

// Sensor noise (seeded): encoder, joint velocity, IMU attitude and rate, 1 sigma.
// Optionally an AHRS tilt bias (world frame: reported = bias * true) and
// accelerometer noise and bias.
struct Noise {
  double joint_rad = 0, joint_vel_radps = 0, imu_att_rad = 0, imu_rate_radps = 0;
  Vec3 tilt_bias_W_rad = Vec3::Zero();
  double acc_mps2 = 0;
  Vec3 acc_bias_T_mps2 = Vec3::Zero();
};

estimation::Measurements measure(const stride::simhost::GroundTruth& t, const Noise& nz,
                                 std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0, 1);
  estimation::Measurements m;
  m.t_s = t.t_s;
  for (int i = 0; i < kNumLegJoints; ++i) {
    m.joint_pos_rad[static_cast<std::size_t>(i)] =
        t.q[static_cast<std::size_t>(kQLeftHip + i)] + nz.joint_rad * n01(rng);
    m.joint_vel_radps[static_cast<std::size_t>(i)] =
        t.u[static_cast<std::size_t>(kULeftHip + i)] + nz.joint_vel_radps * n01(rng);
  }
  const Eigen::Quaterniond dq(Eigen::AngleAxisd(nz.imu_att_rad * n01(rng), Vec3::UnitX()) *
                              Eigen::AngleAxisd(nz.imu_att_rad * n01(rng), Vec3::UnitY()));
  const double tb = nz.tilt_bias_W_rad.norm();
  const Eigen::Quaterniond B = tb > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(tb, nz.tilt_bias_W_rad / tb))
                                      : Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond qt =
      B * Eigen::Quaterniond(t.quat_WT[0], t.quat_WT[1], t.quat_WT[2], t.quat_WT[3]) * dq;
  m.quat_WT = {qt.w(), qt.x(), qt.y(), qt.z()};
  for (int i = 0; i < 3; ++i)
    m.omega_T_radps[static_cast<std::size_t>(i)] =
        t.omega_T_radps[static_cast<std::size_t>(i)] + nz.imu_rate_radps * n01(rng);
  for (int l = 0; l < 2; ++l)
    m.foot_force_W_N[static_cast<std::size_t>(l)] = t.foot[static_cast<std::size_t>(l)].f_W_N;
  if (nz.acc_mps2 > 0 || nz.acc_bias_T_mps2.norm() > 0) {
    for (int i = 0; i < 3; ++i)
      m.acc_T_mps2[static_cast<std::size_t>(i)] =
          t.f_T_imu_mps2[static_cast<std::size_t>(i)] + nz.acc_bias_T_mps2[i] + nz.acc_mps2 * n01(rng);
  } else {
    m.acc_T_mps2 = t.f_T_imu_mps2;
  }
  return m;
}

Vec3 v3(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

// The ICS map of the estimate, applied to ground-truth vectors.
Vec3 to_ics(const estimation::Estimate& e, const Vec3& v) {
  const double c = std::cos(e.heading_rad), s = std::sin(e.heading_rad);
  return Vec3(c * v.x() + s * v.y(), e.mirror * (-s * v.x() + c * v.y()), v.z());
}

struct Bounds {
  double c, cv, sw, swv, torso;
};

void run(const Noise& nz, const Bounds& bound) {
  std::mt19937_64 rng(99);
  Model model;
  stride::simhost::World world;
  world.reset_standing(0.7);
  estimation::StateEstimator est(model);
  lowlevel::LowLevelController ctl(model);
  const double dt = stride::tables::kControlPeriod_s;
  ASSERT_EQ(est.reset(measure(world.truth(), nz, rng)), Status::kOk);

  double e_c = 0, e_cv = 0, e_sw = 0, e_swv = 0, e_torso = 0;
  std::vector<std::pair<Phase, Side>> seq;
  Vec3 swing_start = Vec3::Zero();
  bool lifted = false, landed = false;
  double t_lift = 0, t_since_at_land = -1;
  const int n = static_cast<int>(4.5 / dt + 0.5);
  for (int k = 0; k < n; ++k) {
    const auto& t = world.truth();
    ASSERT_EQ(est.update(measure(t, nz, rng)), Status::kOk);
    const auto& e = est.estimate();
    if (seq.empty() || seq.back().first != e.phase || seq.back().second != e.stance)
      seq.emplace_back(e.phase, e.stance);

    // Estimate vs truth, in the estimate's own ICS frame.
    const auto st = static_cast<std::size_t>(side_index(e.stance));
    const auto sw = 1 - st;
    const Vec3 p_st = v3(t.foot[st].p_W_m), v_st = v3(t.foot[st].v_W_mps);
    e_c = std::max(e_c, (e.c_ics_m - to_ics(e, v3(t.p_W_com_m) - p_st)).norm());
    e_cv = std::max(e_cv, (e.cdot_ics_mps - to_ics(e, v3(t.v_W_com_mps) - v_st)).norm());
    e_sw = std::max(e_sw, (e.p_ics_swing_m - to_ics(e, v3(t.foot[sw].p_W_m) - p_st)).norm());
    e_swv = std::max(e_swv, (e.v_ics_swing_mps - to_ics(e, v3(t.foot[sw].v_W_mps) - v_st)).norm());
    e_torso = std::max(e_torso, (e.p_W_torso_m - Vec3(t.q[4], t.q[5], t.q[6])).norm());

    // A stand-in high level: CoM over the left foot, then lift the right foot
    // 5 cm at 2.0 s, hold, put it down at 3.2 s.
    lowlevel::LowLevelCommand cmd;
    const Vec3 target = e.p_W_foot_m[0];
    const Vec3 cerr = target - e.com_W_m;
    cmd.cddot_x_des_mps2 = 6.25 * cerr.x() - 5.0 * e.comdot_W_mps.x();
    cmd.cddot_y_des_mps2 = 6.25 * cerr.y() - 5.0 * e.comdot_W_mps.y();
    const double time = t.t_s;
    if (time >= 2.0 && !landed) {
      if (!lifted) {
        lifted = true;
        t_lift = time;
        swing_start = e.p_W_foot_m[1];
      }
      cmd.lift[1] = true;
      const double z_goal = (time < 3.2) ? 0.05 : -0.02;
      const Vec3 goal = swing_start + Vec3(0, 0, z_goal);
      cmd.pddot_swing_des_W_mps2 = 100.0 * (goal - e.p_W_foot_m[1]) - 20.0 * e.v_W_foot_mps[1];
      if (time > 3.2 && e.contact[1]) {
        landed = true;
        t_since_at_land = e.t_since_transition_s;
      }
    }
    lowlevel::LowLevelOutput out;
    if (landed) cmd.lift[1] = false;
    ASSERT_NE(ctl.step(e, est.data(), cmd, dt, out), Status::kNonFinite);
    world.set_actuator_torques(out.tau_Nm);
    world.advance(dt);
    ASSERT_LT(world.truth().tilt_rad, 0.2) << "fell at " << world.truth().t_s;
  }
  (void)t_lift;
  std::printf(
      "noise %.0e/%.0e/%.0e/%.0e: estimator vs truth: CoM(ICS) %.2e m, %.2e m/s; swing(ICS) %.2e m, %.2e "
      "m/s; torso %.2e m; "
      "%zu phases\n",
      nz.joint_rad, nz.joint_vel_radps, nz.imu_att_rad, nz.imu_rate_radps, e_c, e_cv, e_sw, e_swv, e_torso,
      seq.size());
  // Phases: double support (stance = the more loaded foot), single support on
  // the left, double support with the right (touched down last) as stance.
  ASSERT_GE(seq.size(), 3u);
  EXPECT_EQ(seq[seq.size() - 3].first, Phase::kDoubleSupport);
  EXPECT_EQ(seq[seq.size() - 2].first, Phase::kSingleSupport);
  EXPECT_EQ(seq[seq.size() - 2].second, Side::kLeft);
  EXPECT_EQ(seq.back().first, Phase::kDoubleSupport);
  EXPECT_EQ(seq.back().second, Side::kRight);
  EXPECT_TRUE(landed);
  EXPECT_GE(t_since_at_land, 0.0);
  EXPECT_LT(t_since_at_land, 0.01);  // the touchdown is the latest transition
  EXPECT_LT(e_c, bound.c);
  EXPECT_LT(e_cv, bound.cv);
  EXPECT_LT(e_sw, bound.sw);
  EXPECT_LT(e_swv, bound.swv);
  EXPECT_LT(e_torso, bound.torso);
}

// Noise-free sensors: the relative (ICS) quantities are exact kinematics; the
// torso's absolute position carries the ground deflection and creep (mm).
TEST(EstimatorSim, WeightShiftLiftHoldTouchdown) {
  run(Noise{}, Bounds{1e-9, 1e-9, 1e-9, 1e-9, kTorsoPosErr_m});
}

// With sensor noise (encoders 2e-4 rad, joint rates 5e-3 rad/s, IMU 1e-3 rad
// and 5e-3 rad/s, 1 sigma): the stated ICS bounds.
TEST(EstimatorSim, WeightShiftLiftHoldTouchdownWithSensorNoise) {
  run(Noise{2e-4, 5e-3, 1e-3, 5e-3},
      Bounds{kComIcsErr_m, kComIcsVelErr_mps, kSwingIcsErr_m, kSwingIcsVelErr_mps, kTorsoPosErr_m});
}

// The same scenario on sensors with noise and bias as a real robot's: joint
// velocities as a differentiated 16-bit encoder at 400 Hz (0.04 rad/s),
// encoders 5e-5 rad, AHRS tilt bias 1 degree and noise 1e-3 rad, gyro 3e-3
// rad/s, accelerometer noise 0.02 m/s^2 and bias 2 mg. Two estimators see the
// same measurements; the one with every refinement on drives the controller.
// Judged on the RMS error of the Ground CoM velocity against the truth.
constexpr double kFusedComVelRms_mps = 0.025;  ///< asserted for the refined estimator; the default exceeds it

TEST(EstimatorSim, RefinedVsDefaultOnNoisyBiasedSensors) {
  constexpr double kDeg = M_PI / 180.0;
  Noise nz{5e-5, 0.04, 1e-3, 3e-3};
  nz.tilt_bias_W_rad = Vec3(0.6 * kDeg, 0.8 * kDeg, 0.0);
  nz.acc_mps2 = 0.02;
  nz.acc_bias_T_mps2 = Vec3(0.0196, -0.0196, 0.0);
  std::mt19937_64 rng(1001);
  Model model;
  stride::simhost::World world;
  world.reset_standing(0.7);
  estimation::EstimatorConfig on;
  on.debounce_contact = true;
  on.filter_joint_vel = true;
  on.fuse_imu = true;
  on.estimate_tilt_bias = true;
  on.p_T_imu_m = world.config().p_T_imu_m;
  estimation::StateEstimator est_new(model, on), est_old(model);
  lowlevel::LowLevelController ctl(model);
  const double dt = stride::tables::kControlPeriod_s;
  const auto m0 = measure(world.truth(), nz, rng);
  ASSERT_EQ(est_new.reset(m0), Status::kOk);
  ASSERT_EQ(est_old.reset(m0), Status::kOk);
  double se_new = 0, se_old = 0, sc_new = 0, sc_old = 0;
  int n_samples = 0, tr_new = 0, tr_old = 0;
  Vec3 swing_start = Vec3::Zero();
  bool lifted = false, landed = false;
  const int n = static_cast<int>(4.5 / dt + 0.5);
  for (int k = 0; k < n; ++k) {
    const auto& t = world.truth();
    const auto m = measure(t, nz, rng);
    ASSERT_EQ(est_new.update(m), Status::kOk);
    ASSERT_EQ(est_old.update(m), Status::kOk);
    const auto& e = est_new.estimate();
    if (k > 40) {  // after the first 0.1 s
      se_new += (e.comdot_W_mps - v3(t.v_W_com_mps)).squaredNorm();
      se_old += (est_old.estimate().comdot_W_mps - v3(t.v_W_com_mps)).squaredNorm();
      // The CoM relative to the stance foot (ICS), what the balance acts on.
      for (const estimation::Estimate* x : {&e, &est_old.estimate()}) {
        const Vec3 p_st = v3(t.foot[static_cast<std::size_t>(side_index(x->stance))].p_W_m);
        const double err2 = (x->c_ics_m - to_ics(*x, v3(t.p_W_com_m) - p_st)).head<2>().squaredNorm();
        (x == &e ? sc_new : sc_old) += err2;
      }
      ++n_samples;
    }
    tr_new = e.transitions;
    tr_old = est_old.estimate().transitions;
    lowlevel::LowLevelCommand cmd;
    const Vec3 cerr = e.p_W_foot_m[0] - e.com_W_m;
    cmd.cddot_x_des_mps2 = 6.25 * cerr.x() - 5.0 * e.comdot_W_mps.x();
    cmd.cddot_y_des_mps2 = 6.25 * cerr.y() - 5.0 * e.comdot_W_mps.y();
    if (t.t_s >= 2.0 && !landed) {
      if (!lifted) {
        lifted = true;
        swing_start = e.p_W_foot_m[1];
      }
      cmd.lift[1] = true;
      const Vec3 goal = swing_start + Vec3(0, 0, t.t_s < 3.2 ? 0.05 : -0.02);
      cmd.pddot_swing_des_W_mps2 = 100.0 * (goal - e.p_W_foot_m[1]) - 20.0 * e.v_W_foot_mps[1];
      if (t.t_s > 3.2 && e.contact[1]) landed = true;
    }
    if (landed) cmd.lift[1] = false;
    lowlevel::LowLevelOutput out;
    ASSERT_NE(ctl.step(e, est_new.data(), cmd, dt, out), Status::kNonFinite);
    world.set_actuator_torques(out.tau_Nm);
    world.advance(dt);
    ASSERT_LT(world.truth().tilt_rad, 0.2) << "fell at " << world.truth().t_s;
  }
  const double rms_new = std::sqrt(se_new / n_samples), rms_old = std::sqrt(se_old / n_samples);
  const double bias_err_deg = (est_new.estimate().tilt_bias_W_rad - nz.tilt_bias_W_rad).norm() / kDeg;
  std::printf(
      "noisy, biased sensors, %d samples: CoM velocity RMS error refined %.4f m/s, default %.4f m/s; "
      "CoM (ICS, xy) RMS error refined %.4f m, default %.4f m; tilt bias error %.3f deg; transitions %d vs "
      "%d\n",
      n_samples, rms_new, rms_old, std::sqrt(sc_new / n_samples), std::sqrt(sc_old / n_samples), bias_err_deg,
      tr_new, tr_old);
  EXPECT_TRUE(landed);
  EXPECT_LT(rms_new, kFusedComVelRms_mps);
  EXPECT_LT(std::sqrt(sc_new / n_samples), std::sqrt(sc_old / n_samples));  // the tilt bias removed
  EXPECT_GT(rms_old, kFusedComVelRms_mps);  // the default estimator fails the same bound
  EXPECT_LT(bias_err_deg, 0.25);            // the accelerometer's own 2 mg bias limits it to about 0.16 deg
}

}  // namespace
