// Single support on the simulated robot (simhost's World) under the low
// level, as the walk controller will use it: shift the CoM over the left foot
// (a PD toward the stance foot), lift the right foot with cmd.lift while its
// sensor still sees load, raise it to 8 cm along a commanded acceleration
// profile, hold it there for 2 s on one foot, lower it and stand on both feet
// again. Asserts that the robot stays upright with the stance foot still and
// that the swing foot follows the commanded profile within stated errors
// (ground truth from the simulator).
#include <gtest/gtest.h>

#include <cmath>

#include "stand_sim_harness.h"

namespace {

using namespace stride::test::stand;
using estimation::Phase;

// The swing profile (Ground, relative to where the foot stood): a smooth
// raise by kLift_m over kRaise_s (z = h (1 - cos(pi s))/2), a hold, a smooth
// lowering to 1 cm below the ground (so that it lands) over kRaise_s.
constexpr double kLift_m = 0.08;
constexpr double kRaise_s = 0.5;
constexpr double kHold_s = 2.0;
// Swing feedback on top of the profile's acceleration (what a high level adds).
constexpr double kSwingKp_1ps2 = 100.0;
constexpr double kSwingKd_1ps = 20.0;
// CoM over the stance foot: PD toward it (the walk controller's job in the end).
// (The demand stays inside the support polygon: |cddot| <= kp 0.1 m ~ 0.9 m/s^2.)
constexpr double kComKp_1ps2 = 9.0;
constexpr double kComKd_1ps = 6.0;
// Back to the middle after the touchdown: the CoM starts over one foot, so the
// CoP can lead it by only w_f (|cddot| <= w_f g / h ~ 0.5 m/s^2): softer.
constexpr double kComBackKp_1ps2 = 4.0;
constexpr double kComBackKd_1ps = 4.0;

// Bounds asserted (raise + hold + lowering, until the touchdown):
constexpr double kSwingPosErr_m = 0.005;      ///< |p_swing - p_ref|, truth
constexpr double kSwingAccErr_mps2 = 0.5;     ///< |pddot_swing (truth, 2.5 ms difference) - commanded|, RMS
constexpr double kSwingAccErrMax_mps2 = 2.0;  ///< the same, worst cycle
constexpr double kStanceMove_m = 0.005;       ///< stance foot horizontal motion, whole run (friction spring)
constexpr double kStanceMoveSs_m = 0.0005;    ///< the same from lift-off to touchdown
constexpr double kTilt_rad = 0.03;            ///< torso tilt, any time
constexpr double kComOverFoot_m = 0.02;       ///< |CoM_xy - stance foot| during the hold
// Estimator vs ground truth, noise-free sensors, ICS frame (relative to the
// stance foot), every cycle of the run: relative quantities are pure leg
// kinematics plus the IMU, so exact to round-off (with seeded sensor noise:
// tests/estimation/estimator_sim_test.cc).
constexpr double kEstComIcs_m = 1e-9;
constexpr double kEstComIcsVel_mps = 1e-9;
constexpr double kEstSwingIcs_m = 1e-9;
constexpr double kEstSwingIcsVel_mps = 1e-9;

struct Profile {
  double z, zd, zdd;
};
Profile raise(double s_time, double dur, double from, double to) {
  const double s = std::min(std::max(s_time / dur, 0.0), 1.0);
  const double h = to - from;
  const double inside = (s_time > 0 && s_time < dur) ? 1.0 : 0.0;
  return {from + 0.5 * h * (1 - std::cos(M_PI * s)), inside * 0.5 * h * M_PI / dur * std::sin(M_PI * s),
          inside * 0.5 * h * (M_PI / dur) * (M_PI / dur) * std::cos(M_PI * s)};
}

TEST(SingleSupportSim, StandsOnOneFootWithTheOtherLiftedAndHeld) {
  Model model;
  stride::simhost::World world;
  world.reset_standing(knee_for_height(model, stride::tables::kLipmHeight_m));
  estimation::StateEstimator est(model);
  lowlevel::LowLevelController ctl(model);
  const double dt = stride::tables::kControlPeriod_s;
  ASSERT_EQ(est.reset(measure(world.truth())), Status::kOk);
  const Vec3 swing0(world.truth().foot[1].p_W_m[0], world.truth().foot[1].p_W_m[1],
                    world.truth().foot[1].p_W_m[2]);
  const Vec3 stance0(world.truth().foot[0].p_W_m[0], world.truth().foot[0].p_W_m[1],
                     world.truth().foot[0].p_W_m[2]);

  enum { kShift, kRaise, kHoldUp, kLower, kDown } stage = kShift;
  double t_stage = 0.0;
  Vec3 swing_start = Vec3::Zero();
  Vec3 a_cmd_prev = Vec3::Zero(), v_prev = Vec3::Zero();
  bool have_prev = false;
  double pos_err = 0, pos_err_abs = 0, acc_err_max = 0, acc_err_sq = 0, stance_move = 0, tilt = 0,
         com_off = 0, z_min_hold = 1e9, z_max_hold = 0;
  int acc_n = 0, infeasible_ss = 0, saturated = 0, ss_cycles = 0;
  double t_lift = -1, t_land = -1;
  double est_c = 0, est_cv = 0, est_sw = 0, est_swv = 0;
  double tilt_stage[5] = {0, 0, 0, 0, 0};
  int infeasible_stage[5] = {0, 0, 0, 0, 0};
  Vec3 stance_at_lift = Vec3::Zero();
  double stance_move_ss = 0;
  const int n = static_cast<int>(7.0 / dt + 0.5);
  for (int k = 0; k < n; ++k) {
    const auto& t = world.truth();
    ASSERT_EQ(est.update(measure(t)), Status::kOk);
    const auto& e = est.estimate();
    const double time = t.t_s;
    const Vec3 sw_true(t.foot[1].p_W_m[0], t.foot[1].p_W_m[1], t.foot[1].p_W_m[2]);
    const Vec3 sw_v_true(t.foot[1].v_W_mps[0], t.foot[1].v_W_mps[1], t.foot[1].v_W_mps[2]);

    // The acceleration the swing foot had over the last cycle (truth) against
    // what was commanded for it.
    if (have_prev && (stage == kRaise || stage == kHoldUp || stage == kLower) && !e.contact[1]) {
      const double err = ((sw_v_true - v_prev) / dt - a_cmd_prev).norm();
      acc_err_max = std::max(acc_err_max, err);
      acc_err_sq += err * err;
      ++acc_n;
    }
    have_prev = false;

    // Estimator vs truth in the estimate's own ICS frame (relative to the
    // stance foot; the heading and mirror of the estimate), every cycle.
    {
      const auto sti = static_cast<std::size_t>(side_index(e.stance));
      const auto swi = 1 - sti;
      const double ch = std::cos(e.heading_rad), sh = std::sin(e.heading_rad);
      auto to_ics = [&](const std::array<double, 3>& a, const std::array<double, 3>& b) {
        const Vec3 v(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
        return Vec3(ch * v.x() + sh * v.y(), e.mirror * (-sh * v.x() + ch * v.y()), v.z());
      };
      est_c = std::max(est_c, (e.c_ics_m - to_ics(t.p_W_com_m, t.foot[sti].p_W_m)).norm());
      est_cv = std::max(est_cv, (e.cdot_ics_mps - to_ics(t.v_W_com_mps, t.foot[sti].v_W_mps)).norm());
      est_sw = std::max(est_sw, (e.p_ics_swing_m - to_ics(t.foot[swi].p_W_m, t.foot[sti].p_W_m)).norm());
      est_swv =
          std::max(est_swv, (e.v_ics_swing_mps - to_ics(t.foot[swi].v_W_mps, t.foot[sti].v_W_mps)).norm());
    }

    lowlevel::LowLevelCommand cmd;
    const Vec3 target = e.p_W_foot_m[0];  // CoM over the left (stance) foot
    cmd.cddot_x_des_mps2 = kComKp_1ps2 * (target.x() - e.com_W_m.x()) - kComKd_1ps * e.comdot_W_mps.x();
    cmd.cddot_y_des_mps2 = kComKp_1ps2 * (target.y() - e.com_W_m.y()) - kComKd_1ps * e.comdot_W_mps.y();
    const Vec3 c_rel = e.com_W_m - target;
    if (stage == kShift && time > 0.5 && c_rel.head<2>().norm() < 0.005 &&
        e.comdot_W_mps.head<2>().norm() < 0.01) {
      stage = kRaise;
      t_stage = time;
      t_lift = time;
    }
    const double s = time - t_stage;
    if (stage == kRaise && s >= kRaise_s) {
      stage = kHoldUp;
      t_stage = time;
    } else if (stage == kHoldUp && s >= kHold_s) {
      stage = kLower;
      t_stage = time;
    }
    if (stage == kRaise || stage == kHoldUp || stage == kLower) {
      const double st = time - t_stage;
      const Profile p = stage == kRaise    ? raise(st, kRaise_s, 0.0, kLift_m)
                        : stage == kHoldUp ? Profile{kLift_m, 0.0, 0.0}
                                           : raise(st, kRaise_s, kLift_m, -0.01);
      if (swing_start.isZero()) swing_start = e.p_W_foot_m[1];  // the estimate at lift-off
      const Vec3 p_ref = swing_start + Vec3(0, 0, p.z), v_ref(0, 0, p.zd), a_ref(0, 0, p.zdd);
      // Feedback on the estimate (what the robot knows); the error bound on truth.
      cmd.pddot_swing_des_W_mps2 =
          a_ref + kSwingKp_1ps2 * (p_ref - e.p_W_foot_m[1]) + kSwingKd_1ps * (v_ref - e.v_W_foot_mps[1]);
      cmd.lift[1] = true;  // the whole swing (at least: while the sensor still sees load)
      if (stage == kLower && st > 0.2 && e.contact[1]) {
        stage = kDown;
        t_land = time;
        cmd.lift[1] = false;
      } else if (!e.contact[1]) {
        // Relative to the stance foot, both sides: the estimate pins the
        // stance foot at z = 0 while the simulated contact deflects by ~5 mm
        // under the whole weight, an offset of the frame, not a tracking error.
        const Vec3 st_true(t.foot[0].p_W_m[0], t.foot[0].p_W_m[1], t.foot[0].p_W_m[2]);
        pos_err = std::max(pos_err, ((sw_true - st_true) - (p_ref - e.p_W_foot_m[0])).norm());
        pos_err_abs = std::max(pos_err_abs, (sw_true - p_ref).norm());
        a_cmd_prev = cmd.pddot_swing_des_W_mps2;
        v_prev = sw_v_true;
        have_prev = true;
      }
      if (stage == kHoldUp) {
        z_min_hold = std::min(z_min_hold, sw_true.z() - t.foot[0].p_W_m[2]);
        z_max_hold = std::max(z_max_hold, sw_true.z() - t.foot[0].p_W_m[2]);
        com_off = std::max(com_off, (Vec3(t.p_W_com_m[0], t.p_W_com_m[1], 0) -
                                     Vec3(t.foot[0].p_W_m[0], t.foot[0].p_W_m[1], 0))
                                        .norm());
      }
    }
    if (stage == kDown) {  // both feet: CoM back between them
      const Vec3 mid = 0.5 * (e.p_W_foot_m[0] + e.p_W_foot_m[1]);
      cmd.cddot_x_des_mps2 =
          kComBackKp_1ps2 * (mid.x() - e.com_W_m.x()) - kComBackKd_1ps * e.comdot_W_mps.x();
      cmd.cddot_y_des_mps2 =
          kComBackKp_1ps2 * (mid.y() - e.com_W_m.y()) - kComBackKd_1ps * e.comdot_W_mps.y();
    }
    lowlevel::LowLevelOutput out;
    const Status st = ctl.step(e, est.data(), cmd, dt, out);
    ASSERT_NE(st, Status::kNonFinite);
    infeasible_stage[stage] += out.force_infeasible;
    if (e.phase == Phase::kSingleSupport) {
      ++ss_cycles;
      infeasible_ss += out.force_infeasible;  // includes the touchdown's bounces (reported)
    }
    saturated += out.torque_saturated;
    world.set_actuator_torques(out.tau_Nm);
    world.advance(dt);
    const auto& t2 = world.truth();
    tilt = std::max(tilt, t2.tilt_rad);
    tilt_stage[stage] = std::max(tilt_stage[stage], t2.tilt_rad);
    if (stage == kRaise && stance_at_lift.isZero())
      stance_at_lift = Vec3(t2.foot[0].p_W_m[0], t2.foot[0].p_W_m[1], 0);
    if (stage != kShift && stage != kDown)
      stance_move_ss = std::max(stance_move_ss, std::hypot(t2.foot[0].p_W_m[0] - stance_at_lift.x(),
                                                           t2.foot[0].p_W_m[1] - stance_at_lift.y()));
    stance_move = std::max(stance_move,
                           std::hypot(t2.foot[0].p_W_m[0] - stance0.x(), t2.foot[0].p_W_m[1] - stance0.y()));
    ASSERT_LT(t2.tilt_rad, 0.3) << "fell at " << t2.t_s;
  }
  const auto& tf = world.truth();
  std::printf(
      "by stage (shift, raise, hold, lower, down): max tilt %.3f %.3f %.3f %.3f %.3f rad, infeasible %d %d "
      "%d %d %d "
      "cycles; stance foot moved in single support %.2e m\n",
      tilt_stage[0], tilt_stage[1], tilt_stage[2], tilt_stage[3], tilt_stage[4], infeasible_stage[0],
      infeasible_stage[1], infeasible_stage[2], infeasible_stage[3], infeasible_stage[4], stance_move_ss);
  const double acc_rms = acc_n > 0 ? std::sqrt(acc_err_sq / acc_n) : 1e9;
  std::printf(
      "single support: lift at %.3f s, touchdown at %.3f s (%d SS cycles, %d infeasible, %d saturated); "
      "swing pos err %.2e m (rel. stance; %.2e absolute), acc err rms %.2e max %.2e m/s^2 (%d cycles); hold "
      "height %.4f..%.4f m; "
      "stance foot moved %.2e m; max tilt %.2e rad; CoM-stance foot %.2e m; end: both in contact %d%d, "
      "speed %.2e m/s\n",
      t_lift, t_land, ss_cycles, infeasible_ss, saturated, pos_err, pos_err_abs, acc_rms, acc_err_max, acc_n,
      z_min_hold, z_max_hold, stance_move, tilt, com_off, tf.foot[0].in_contact, tf.foot[1].in_contact,
      std::hypot(tf.v_W_com_mps[0], tf.v_W_com_mps[1]));
  std::printf(
      "estimator vs truth (ICS, whole run incl. lift-off and touchdown): CoM %.2e m, %.2e m/s; swing foot "
      "%.2e m, %.2e m/s\n",
      est_c, est_cv, est_sw, est_swv);
  ASSERT_GT(t_lift, 0.0) << "the CoM never settled over the stance foot";
  EXPECT_LT(est_c, kEstComIcs_m);
  EXPECT_LT(est_cv, kEstComIcsVel_mps);
  EXPECT_LT(est_sw, kEstSwingIcs_m);
  EXPECT_LT(est_swv, kEstSwingIcsVel_mps);
  EXPECT_GT(t_land, t_lift + kRaise_s + kHold_s + 0.2);
  EXPECT_GE(ss_cycles, static_cast<int>((2 * kRaise_s + kHold_s) / dt) - 20);
  EXPECT_LT(pos_err, kSwingPosErr_m);
  EXPECT_LT(acc_rms, kSwingAccErr_mps2);
  EXPECT_LT(acc_err_max, kSwingAccErrMax_mps2);
  // Height above the stance foot (truth): kLift_m plus the ~5 mm the loaded
  // stance contact sinks relative to the unloaded one at lift-off.
  EXPECT_GT(z_min_hold, kLift_m);
  EXPECT_LT(z_max_hold, kLift_m + 0.01);
  EXPECT_LT(stance_move, kStanceMove_m);
  EXPECT_LT(stance_move_ss, kStanceMoveSs_m);
  EXPECT_LT(tilt, kTilt_rad);
  EXPECT_LT(com_off, kComOverFoot_m);
  // Weight shift and the single support are feasible throughout; after the
  // touchdown the test's return PD asks for more than the CoP can give while
  // the CoM is still over the left foot (and the yaw built up in single
  // support is corrected), so those cycles are only reported.
  for (int i = kShift; i <= kLower; ++i) EXPECT_EQ(infeasible_stage[i], 0) << "stage " << i;
  EXPECT_EQ(saturated, 0);
  EXPECT_TRUE(tf.foot[0].in_contact && tf.foot[1].in_contact);
}

}  // namespace
