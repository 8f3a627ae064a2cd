// The simulated robot (simhost's Simbody world with contact), standing under
// the low-level controller, in process: estimation from the simulated
// sensors, the controller's 12 torques into the world every 2.5 ms.
//  - zero desired CoM accelerations for 10 s: upright and still (drift bound),
//    with the estimator's error against the simulator's ground truth;
//  - pushes in every direction under the firmware's standing chain (the
//    standing policy, or the CoM PD adapter): side, diagonal, forward.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "stand_sim_harness.h"

namespace {

using namespace stride::test::stand;

// Drift bounds asserted over the 10 s (after the first 0.5 s of settling).
constexpr double kComDrift_m = 0.01;       ///< horizontal CoM excursion from its settled place
constexpr double kComSpeedEnd_mps = 0.01;  ///< CoM speed at the end
constexpr double kTiltMax_rad = 0.02;      ///< torso tilt at any time
constexpr double kHeightErr_m = 0.01;      ///< CoM height above the feet vs. h = 0.95 m (settled)
// Estimator error bounds vs. ground truth (standing, whole run).
constexpr double kEstComErr_m = 0.005;
constexpr double kEstComVelErr_mps = 0.02;

TEST(StandingSim, StaysUprightAndStillFor10s) {
  Model model;
  stride::simhost::World world;
  world.reset_standing(knee_for_height(model, stride::tables::kLipmHeight_m));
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
    world.set_actuator_torques(out.tau_Nm);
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
  std::printf(
      "standing 10 s: CoM drift %.2e m, end speed %.2e m/s, max tilt %.2e rad, height err %.2e m; "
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

struct PushCase {
  double impulse_Ns, dir_deg;
};

void expect_recovers(StandHigh high, const std::vector<PushCase>& cases) {
  for (const PushCase& pc : cases) {
    const PushResult r = run_push(high, pc.impulse_Ns, pc.dir_deg);
    std::printf("%s %5.1f N s at %4.0f deg: %s\n", high == StandHigh::kPd ? "PD    " : "policy",
                pc.impulse_Ns, pc.dir_deg, describe(r).c_str());
    EXPECT_TRUE(r.recovered) << pc.impulse_Ns << " N s at " << pc.dir_deg << " deg: " << describe(r);
  }
}

// Side pushes in both directions, diagonals, and forward/backward for
// comparison (directions: 0 = +x forward, 90 = +y left).
TEST(StandingPush, PolicyChainRecoversSideAndDiagonalPushes) {
  ASSERT_TRUE(standing_policy().ready());
  expect_recovers(StandHigh::kPolicy, {{10, 90},
                                       {10, -90},
                                       {20, 90},
                                       {20, -90},
                                       {25, 90},
                                       {25, -90},
                                       {15, 45},
                                       {15, -45},
                                       {15, 135},
                                       {15, -135},
                                       {15, 0},
                                       {15, 180}});
}

TEST(StandingPush, PdChainRecoversSideAndDiagonalPushes) {
  expect_recovers(StandHigh::kPd, {{10, 90},
                                   {10, -90},
                                   {15, 90},
                                   {15, -90},
                                   {10, 45},
                                   {10, -45},
                                   {10, 135},
                                   {10, -135},
                                   {10, 0},
                                   {10, 180}});
}

// The regression above: with the old behaviour (a foot out of contact is a
// swing foot whatever the high level asked) the 10 N s push toward -y is lost.
// Keeps the mechanism honest: if this ever recovers, the held-foot test above
// no longer tests what it says.
TEST(StandingPush, WithoutHoldingUnliftedFeetTheSidePushIsLost) {
  lowlevel::LowLevelConfig llc;
  llc.hold_unlifted_feet = false;
  const PushResult r = run_push(StandHigh::kPd, 10, -90, llc);
  std::printf("PD 10 N s at -90 deg, hold_unlifted_feet = false: %s\n", describe(r).c_str());
  EXPECT_FALSE(r.recovered);
  const PushResult held = run_push(StandHigh::kPd, 10, -90);
  EXPECT_TRUE(held.recovered) << describe(held);
  EXPECT_GT(held.held_cycles, 0) << "the push no longer unloads a foot: pick a harder one";
}

}  // namespace
