// The state estimator against the simulator's ground truth through a weight
// shift, a lift-off of the right foot, a held single support on the left foot
// and a touchdown, with the low-level controller in the loop (simhost's world,
// in process). Asserts the phase/stance sequence and the ICS error bounds.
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
struct Noise {
  double joint_rad = 0, joint_vel_radps = 0, imu_att_rad = 0, imu_rate_radps = 0;
};

estimation::Measurements measure(const stride::simhost::GroundTruth& t, const Noise& nz, std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0, 1);
  estimation::Measurements m;
  m.t_s = t.t_s;
  for (int i = 0; i < kNumLegJoints; ++i) {
    m.joint_pos_rad[static_cast<std::size_t>(i)] = t.q[static_cast<std::size_t>(kQLeftHip + i)] + nz.joint_rad * n01(rng);
    m.joint_vel_radps[static_cast<std::size_t>(i)] =
        t.u[static_cast<std::size_t>(kULeftHip + i)] + nz.joint_vel_radps * n01(rng);
  }
  const Eigen::Quaterniond dq(Eigen::AngleAxisd(nz.imu_att_rad * n01(rng), Vec3::UnitX()) *
                              Eigen::AngleAxisd(nz.imu_att_rad * n01(rng), Vec3::UnitY()));
  const Eigen::Quaterniond qt = Eigen::Quaterniond(t.quat_WT[0], t.quat_WT[1], t.quat_WT[2], t.quat_WT[3]) * dq;
  m.quat_WT = {qt.w(), qt.x(), qt.y(), qt.z()};
  for (int i = 0; i < 3; ++i) m.omega_T_radps[static_cast<std::size_t>(i)] = t.omega_T_radps[static_cast<std::size_t>(i)] + nz.imu_rate_radps * n01(rng);
  for (int l = 0; l < 2; ++l) m.foot_force_W_N[static_cast<std::size_t>(l)] = t.foot[static_cast<std::size_t>(l)].f_W_N;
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
  world.resetStanding(0.7);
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
    if (seq.empty() || seq.back().first != e.phase || seq.back().second != e.stance) seq.emplace_back(e.phase, e.stance);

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
    world.setActuatorTorques(out.tau_Nm);
    world.advance(dt);
    ASSERT_LT(world.truth().tilt_rad, 0.2) << "fell at " << world.truth().t_s;
  }
  (void)t_lift;
  std::printf("noise %.0e/%.0e/%.0e/%.0e: estimator vs truth: CoM(ICS) %.2e m, %.2e m/s; swing(ICS) %.2e m, %.2e m/s; torso %.2e m; "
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
  run(Noise{2e-4, 5e-3, 1e-3, 5e-3}, Bounds{kComIcsErr_m, kComIcsVelErr_mps, kSwingIcsErr_m, kSwingIcsVelErr_mps, kTorsoPosErr_m});
}

}  // namespace
