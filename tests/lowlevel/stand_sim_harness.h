#pragma once
// Shared by standing_sim_test.cc and push_limits_test.cc: the simulated robot
// (simhost's World) under the core standing chain, in process.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/core/policy/standing.h"
#include "stride/simhost/world.h"
#include "stride/tables/blobs.h"

namespace stride::test::stand {

using namespace stride::core;
using namespace stride::core::model;

inline estimation::Measurements measure(const stride::simhost::GroundTruth& t) {
  estimation::Measurements m;
  m.t_s = t.t_s;
  for (int i = 0; i < kNumLegJoints; ++i) {
    m.joint_pos_rad[static_cast<std::size_t>(i)] = t.q[static_cast<std::size_t>(kQLeftHip + i)];
    m.joint_vel_radps[static_cast<std::size_t>(i)] = t.u[static_cast<std::size_t>(kULeftHip + i)];
    m.joint_torque_Nm[static_cast<std::size_t>(i)] = t.tau_applied[static_cast<std::size_t>(i)];
  }
  m.quat_WT = t.quat_WT;
  m.omega_T_radps = t.omega_T_radps;
  for (int l = 0; l < 2; ++l)
    m.foot_force_W_N[static_cast<std::size_t>(l)] = t.foot[static_cast<std::size_t>(l)].f_W_N;
  return m;
}

// Knee angle of simhost's standing pose that puts the CoM at h above the feet.
inline double knee_for_height(const Model& model, double h) {
  double lo = 0.0, hi = 1.5;
  Data d;
  for (int i = 0; i < 60; ++i) {
    const double k = 0.5 * (lo + hi);
    const auto qa = stride::simhost::World::standing_q(k);
    VecQ q;
    for (int j = 0; j < kNq; ++j) q[j] = qa[static_cast<std::size_t>(j)];
    forward_kinematics(model, q, VecU::Zero(), d);
    const double ch = d.com_W_m.z() - d.p_W_foot_m[0].z();
    (ch > h ? lo : hi) = k;
  }
  return 0.5 * (lo + hi);
}

// ---------------------------------------------------------------------------
// Pushes: the standing chain of the firmware (StateEstimator -> the standing
// policy or the CoM PD -> LowLevelController -> the simulated robot), in
// process, pushed at the torso CoM for 0.1 s at t = 1 s (as the experiments'
// stand_push scenarios), in every direction.
//
// Regression: a 10 N s push toward -y unloaded the left
// foot below the estimator's contact_off (25 N); the low level then planned
// single support on the right foot with the (zero) commanded swing
// acceleration, the left foot hovered off the ground with the CoM 10 cm
// outside the stance foot, and the robot fell to the left (the same push
// toward +y happened to leave 26 N on the right foot and recovered). The low
// level now plans a foot as a contact until the high level lifts it
// (LowLevelConfig::hold_unlifted_feet), with little shear on it while its
// sensor sees no load (held_limit_scale).

enum class StandHigh { kPd, kPolicy };

/// The firmware's CoM PD adapter gains (firmware/include/stride/firmware/core_stand.h).
constexpr double kPdKp_1ps2 = 20.0;
constexpr double kPdKd_1ps = 9.0;

// "Recovered": never fell (torso tilt over 0.5 rad or torso CoM below 0.6 m,
// simhost's criterion is 45 deg / 0.6 m) and at the end (5 s after the push)
// upright, still, CoM back over the feet, both feet where they stood.
constexpr double kRecTilt_rad = 0.02;
constexpr double kRecSpeed_mps = 0.02;
constexpr double kRecComOffset_m = 0.02;  ///< |CoM_xy - midpoint of the feet| at the end
constexpr double kRecFootMove_m = 0.02;   ///< as the experiments' "stepped" threshold

struct PushResult {
  bool fell = false, recovered = false;
  double max_tilt = 0, end_tilt = 0, end_speed = 0, end_offset = 0, max_foot_move = 0;
  int held_cycles = 0, infeasible = 0;
};

inline const policy::StandingController& standing_policy() {
  static policy::PolicyTables walking;
  static policy::StandingTables standing;
  static policy::StandingController sc;
  if (!sc.ready()) {
    policy::AssemblyReport rep;
    (void)policy::assemble_policy_tables(stride::tables::embedded_blobs(), &walking, &standing, &rep);
    if (rep.standing_complete)
      (void)policy::StandingController::build(standing.stand_x, standing.stand_y, {}, &sc);
  }
  return sc;
}

inline PushResult run_push(StandHigh high, double impulse_Ns, double dir_deg,
                           const lowlevel::LowLevelConfig& llc = {}) {
  PushResult r;
  Model model;
  stride::simhost::World world;
  world.reset_standing(knee_for_height(model, stride::tables::kLipmHeight_m));
  estimation::StateEstimator est(model);
  lowlevel::LowLevelController ctl(model, llc);
  const policy::StandingController& sc = standing_policy();
  const double dt = stride::tables::kControlPeriod_s;
  if (est.reset(measure(world.truth())) != Status::kOk) return r;
  std::array<std::array<double, 3>, 2> foot0{world.truth().foot[0].p_W_m, world.truth().foot[1].p_W_m};
  const double t_push = 1.0, push_s = 0.1, t_end = t_push + 5.0;
  const double a = dir_deg * M_PI / 180.0, f = impulse_Ns / push_s;
  const int n = static_cast<int>(t_end / dt + 0.5);
  for (int k = 0; k < n; ++k) {
    const auto& t = world.truth();
    const bool pushing = t.t_s >= t_push - 1e-9 && t.t_s < t_push + push_s - 1e-9;
    world.set_push_force({pushing ? f * std::cos(a) : 0.0, pushing ? f * std::sin(a) : 0.0, 0.0});
    if (est.update(measure(t)) != Status::kOk) return r;
    const auto& e = est.estimate();
    const Vec3 mid = 0.5 * (e.p_W_foot_m[0] + e.p_W_foot_m[1]);
    const Vec3 c = e.com_W_m - mid;
    lowlevel::LowLevelCommand cmd;
    if (high == StandHigh::kPolicy) {
      policy::StandingInputs si;
      policy::StandingOutputs so;
      for (int i = 0; i < 2; ++i) {
        si.c_m[i] = c[i];
        si.cdot_mps[i] = e.comdot_W_mps[i];
      }
      const Status s = sc.step(si, so);
      if (s != Status::kOk && s != Status::kOutOfRange) return r;
      cmd.cddot_x_des_mps2 = so.cddot_des_mps2[0];
      cmd.cddot_y_des_mps2 = so.cddot_des_mps2[1];
    } else {
      cmd.cddot_x_des_mps2 = -kPdKp_1ps2 * c.x() - kPdKd_1ps * e.comdot_W_mps.x();
      cmd.cddot_y_des_mps2 = -kPdKp_1ps2 * c.y() - kPdKd_1ps * e.comdot_W_mps.y();
    }
    lowlevel::LowLevelOutput out;
    if (ctl.step(e, est.data(), cmd, dt, out) == Status::kNonFinite) return r;
    r.held_cycles += out.held[0] || out.held[1];
    r.infeasible += out.force_infeasible;
    world.set_actuator_torques(out.tau_Nm);
    world.advance(dt);
    const auto& t2 = world.truth();
    r.max_tilt = std::max(r.max_tilt, t2.tilt_rad);
    for (int l = 0; l < 2; ++l) {
      const auto li = static_cast<std::size_t>(l);
      r.max_foot_move = std::max(r.max_foot_move, std::hypot(t2.foot[li].p_W_m[0] - foot0[li][0],
                                                             t2.foot[li].p_W_m[1] - foot0[li][1]));
    }
    if (t2.tilt_rad > 0.5 || t2.p_W_torso_com_m[2] < 0.6 || t2.diverged) {
      r.fell = true;
      return r;
    }
  }
  const auto& tf = world.truth();
  r.end_tilt = tf.tilt_rad;
  r.end_speed = std::hypot(tf.v_W_com_mps[0], tf.v_W_com_mps[1]);
  r.end_offset = std::hypot(tf.p_W_com_m[0] - 0.5 * (tf.foot[0].p_W_m[0] + tf.foot[1].p_W_m[0]),
                            tf.p_W_com_m[1] - 0.5 * (tf.foot[0].p_W_m[1] + tf.foot[1].p_W_m[1]));
  r.recovered = !r.fell && r.end_tilt < kRecTilt_rad && r.end_speed < kRecSpeed_mps &&
                r.end_offset < kRecComOffset_m && r.max_foot_move < kRecFootMove_m && tf.foot[0].in_contact &&
                tf.foot[1].in_contact;
  return r;
}

inline std::string describe(const PushResult& r) {
  char b[256];
  std::snprintf(
      b, sizeof b,
      "fell %d recovered %d: max tilt %.3f rad, end tilt %.1e rad, speed %.1e m/s, CoM offset %.1e m, "
      "feet moved %.1e m; held %d, infeasible %d cycles",
      r.fell, r.recovered, r.max_tilt, r.end_tilt, r.end_speed, r.end_offset, r.max_foot_move, r.held_cycles,
      r.infeasible);
  return b;
}

}  // namespace stride::test::stand
