// The simulated robot (simhost's Simbody world with contact), standing under
// the low-level controller with zero desired CoM accelerations for 10 s, in
// process: estimation from the simulated sensors, the controller's 12 torques
// into the world every 2.5 ms. Asserts that it stays upright and still, and
// states the estimator's error against the simulator's ground truth.
#include <gtest/gtest.h>

#include <cmath>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/simhost/world.h"

namespace {

using namespace stride::core;
using namespace stride::core::model;

// Drift bounds asserted over the 10 s (after the first 0.5 s of settling).
constexpr double kComDrift_m = 0.01;       ///< horizontal CoM excursion from its settled place
constexpr double kComSpeedEnd_mps = 0.01;  ///< CoM speed at the end
constexpr double kTiltMax_rad = 0.02;      ///< torso tilt at any time
constexpr double kHeightErr_m = 0.01;      ///< CoM height above the feet vs. h = 0.95 m (settled)
// Estimator error bounds vs. ground truth (standing, whole run).
constexpr double kEstComErr_m = 0.005;
constexpr double kEstComVelErr_mps = 0.02;

estimation::Measurements measure(const stride::simhost::GroundTruth& t) {
  estimation::Measurements m;
  m.t_s = t.t_s;
  for (int i = 0; i < kNumLegJoints; ++i) {
    m.joint_pos_rad[static_cast<std::size_t>(i)] = t.q[static_cast<std::size_t>(kQLeftHip + i)];
    m.joint_vel_radps[static_cast<std::size_t>(i)] = t.u[static_cast<std::size_t>(kULeftHip + i)];
    m.joint_torque_Nm[static_cast<std::size_t>(i)] = t.tau_applied[static_cast<std::size_t>(i)];
  }
  m.quat_WT = t.quat_WT;
  m.omega_T_radps = t.omega_T_radps;
  for (int l = 0; l < 2; ++l) m.foot_force_W_N[static_cast<std::size_t>(l)] = t.foot[static_cast<std::size_t>(l)].f_W_N;
  return m;
}

// Knee angle of simhost's standing pose that puts the CoM at h above the feet.
double knee_for_height(const Model& model, double h) {
  double lo = 0.0, hi = 1.5;
  Data d;
  for (int i = 0; i < 60; ++i) {
    const double k = 0.5 * (lo + hi);
    const auto qa = stride::simhost::World::standingQ(k);
    VecQ q;
    for (int j = 0; j < kNq; ++j) q[j] = qa[static_cast<std::size_t>(j)];
    forward_kinematics(model, q, VecU::Zero(), d);
    const double ch = d.com_W_m.z() - d.p_W_foot_m[0].z();
    (ch > h ? lo : hi) = k;
  }
  return 0.5 * (lo + hi);
}

TEST(StandingSim, StaysUprightAndStillFor10s) {
  Model model;
  stride::simhost::World world;
  world.resetStanding(knee_for_height(model, stride::tables::kLipmHeight_m));
  estimation::StateEstimator est(model);
  lowlevel::LowLevelController ctl(model);
  const double dt = stride::tables::kControlPeriod_s;
  ASSERT_EQ(est.reset(measure(world.truth())), Status::kOk);

  Vec3 com_settled = Vec3::Zero();
  double max_drift = 0, max_tilt = 0, max_height_err = 0, max_est_com = 0, max_est_vcom = 0, max_base_res = 0;
  int infeasible = 0, saturated = 0;
  const int n = static_cast<int>(10.0 / dt + 0.5);
  for (int k = 0; k < n; ++k) {
    const auto& t = world.truth();
    ASSERT_EQ(est.update(measure(t)), Status::kOk) << "cycle " << k;
    const auto& e = est.estimate();
    // Estimator vs ground truth (the world frame of both starts at the same torso x, y).
    const Vec3 com_true(t.p_W_com_m[0], t.p_W_com_m[1], t.p_W_com_m[2]);
    const Vec3 vcom_true(t.v_W_com_mps[0], t.v_W_com_mps[1], t.v_W_com_mps[2]);
    max_est_com = std::max(max_est_com, (e.com_W_m - com_true).norm());
    max_est_vcom = std::max(max_est_vcom, (e.comdot_W_mps - vcom_true).norm());

    lowlevel::LowLevelCommand cmd;  // zero desired CoM accelerations, yaw 0
    lowlevel::LowLevelOutput out;
    const Status s = ctl.step(e, est.data(), cmd, dt, out);
    ASSERT_NE(s, Status::kNonFinite);
    infeasible += out.force_infeasible;
    saturated += out.torque_saturated;
    max_base_res = std::max(max_base_res, out.base_residual_N);
    world.setActuatorTorques(out.tau_Nm);
    world.advance(dt);

    const auto& t2 = world.truth();
    max_tilt = std::max(max_tilt, t2.tilt_rad);
    const Vec3 com(t2.p_W_com_m[0], t2.p_W_com_m[1], t2.p_W_com_m[2]);
    if (t2.t_s >= 0.5 && com_settled.isZero()) com_settled = com;
    if (t2.t_s >= 0.5) {
      max_drift = std::max(max_drift, (com - com_settled).head<2>().norm());
      const double feet_z = 0.5 * (t2.foot[0].p_W_m[2] + t2.foot[1].p_W_m[2]);
      max_height_err = std::max(max_height_err, std::abs(com.z() - feet_z - stride::tables::kLipmHeight_m));
    }
    ASSERT_TRUE(t2.foot[0].in_contact && t2.foot[1].in_contact) << "a foot left the ground at " << t2.t_s;
  }
  const auto& tf = world.truth();
  const double v_end = Vec3(tf.v_W_com_mps[0], tf.v_W_com_mps[1], tf.v_W_com_mps[2]).norm();
  std::printf("standing 10 s: CoM drift %.2e m, end speed %.2e m/s, max tilt %.2e rad, height err %.2e m; "
              "estimator CoM err %.2e m, CoM vel err %.2e m/s; base residual %.2e N; infeasible %d, saturated %d "
              "cycles\n",
              max_drift, v_end, max_tilt, max_height_err, max_est_com, max_est_vcom, max_base_res, infeasible,
              saturated);
  EXPECT_LT(max_drift, kComDrift_m);
  EXPECT_LT(v_end, kComSpeedEnd_mps);
  EXPECT_LT(max_tilt, kTiltMax_rad);
  EXPECT_LT(max_height_err, kHeightErr_m);
  EXPECT_LT(max_est_com, kEstComErr_m);
  EXPECT_LT(max_est_vcom, kEstComVelErr_mps);
  EXPECT_EQ(infeasible, 0);
  EXPECT_EQ(saturated, 0);
}

}  // namespace
