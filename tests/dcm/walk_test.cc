// The DCM planner walking a LIPM point mass in closed loop at 400 Hz: the CoM
// moves by the LIPM with the CoP the planner's cddot_des implies (held over four
// sub-steps per cycle, and checked to lie within the support), the swing foot
// follows pddot_swing_des, the swing foot touches down and the trailing foot lifts
// off when the planner says transition_due. From standing: 20 s at 0.5 m/s, then
// the same with a lateral and a forward push.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "stride/core/dcm/dcm_planner.h"

namespace {
using namespace stride::core;
using namespace stride::core::dcm;
using policy::CoordinatorOutputs;
using policy::Phase;
using policy::Side;

struct Push {
  double t_s;
  double dv_mps[2];  // CoM velocity change (world)
};

struct WalkResult {
  bool fell = false;
  double t_end_s = 0.0;
  int steps = 0;
  int cop_violations = 0;
  double max_landing_error_m = 0.0;  // |swing foot - planned place| at touchdown
  double max_touchdown_speed_mps = 0.0;
  double min_swing_apex_m = 1e9;  // the lowest apex of a swing
  double min_z_m = 0.0;
  std::vector<double> step_len_m, step_width_m, step_time_s, ds_time_s, t_touchdown_s;
  std::vector<double> com_x_m, t_s;  // per cycle
};

WalkResult walk(DcmPlanner& pl, double duration_s, double v_des, const std::vector<Push>& pushes) {
  const double dt = 1.0 / 400.0;
  const int kSub = 4;
  const double w = pl.omega_1ps(), w2 = w * w;
  const DcmConfig& cfg = pl.config();
  WalkResult r;
  double c[2] = {0.0, 0.0}, cd[2] = {0.0, 0.0};
  double foot[2][3] = {{0.0, 0.1, 0.0}, {0.0, -0.1, 0.0}};  // left, right (world)
  double foot_v[2][3] = {};
  Side stance = Side::kLeft;  // the next stance foot: the right foot lifts first
  Phase phase = Phase::kDoubleSupport;
  double t = 0.0, t_phase = 0.0, v_cmd = 0.0, apex = 0.0;
  std::size_t next_push = 0;
  pl.on_phase_change(phase, stance);
  while (t < duration_s) {
    if (next_push < pushes.size() && t >= pushes[next_push].t_s) {
      cd[0] += pushes[next_push].dv_mps[0];
      cd[1] += pushes[next_push].dv_mps[1];
      ++next_push;
    }
    v_cmd = std::min(v_des, v_cmd + 0.5 * dt);  // the gait's ramp
    const int st = stance == Side::kLeft ? 0 : 1, sw = 1 - st;
    gait::StepPlanInputs in;
    in.state.phase = phase;
    in.state.stance = stance;
    for (int k = 0; k < 2; ++k) {
      in.state.c_m[k] = c[k] - foot[st][k];
      in.state.cdot_mps[k] = cd[k];
    }
    if (phase == Phase::kSingleSupport) {
      for (int k = 0; k < 3; ++k) {
        in.state.p_swing_m[k] = foot[sw][k] - (k < 2 ? foot[st][k] : 0.0);
        in.state.pdot_swing_mps[k] = foot_v[sw][k];
      }
    }
    in.v_des_mps = v_cmd;
    in.time_in_phase_s = t_phase;
    CoordinatorOutputs out;
    if (pl.plan(in, out) != Status::kOk) {
      r.fell = true;
      break;
    }
    // The CoP the command implies, which must lie in the support.
    double cop[2];
    for (int k = 0; k < 2; ++k) cop[k] = c[k] - out.cddot_des_mps2[k] / w2;
    const double ex = cop[0] - foot[st][0], ey = cop[1] - foot[st][1];
    bool in_support = std::abs(ex) <= cfg.cop_half_length_m + 1e-9 && std::abs(ey) <= cfg.cop_half_width_m + 1e-9;
    if (phase == Phase::kDoubleSupport && !in_support) {
      // Within the two feet's hull: the foot box at some point of the segment
      // between them (sampled finely). The planner knows the other foot as of its
      // last single-support cycle, one swing-foot step (< 3 mm) before touchdown.
      const double ox = foot[sw][0] - foot[st][0], oy = foot[sw][1] - foot[st][1];
      const double tol = 3e-3;
      for (int j = 0; j <= 2000 && !in_support; ++j) {
        const double l = j / 2000.0;
        in_support = std::abs(ex - l * ox) <= cfg.cop_half_length_m + tol &&
                     std::abs(ey - l * oy) <= cfg.cop_half_width_m + tol;
      }
    }
    if (!in_support) ++r.cop_violations;

    for (int i = 0; i < kSub; ++i) {
      const double h = dt / kSub;
      for (int k = 0; k < 2; ++k) {
        const double a = w2 * (c[k] - cop[k]);
        c[k] += h * cd[k] + 0.5 * h * h * a;
        cd[k] += h * a;
      }
      if (phase == Phase::kSingleSupport) {
        for (int k = 0; k < 3; ++k) {
          foot[sw][k] += h * foot_v[sw][k] + 0.5 * h * h * out.pddot_swing_des_mps2[k];
          foot_v[sw][k] += h * out.pddot_swing_des_mps2[k];
        }
      }
    }
    t += dt;
    t_phase += dt;
    r.com_x_m.push_back(c[0]);
    r.t_s.push_back(t);
    if (phase == Phase::kSingleSupport) {
      apex = std::max(apex, foot[sw][2]);
      r.min_z_m = std::min(r.min_z_m, foot[sw][2]);
    }

    if (std::hypot(c[0] - foot[st][0], c[1] - foot[st][1]) > 0.8) {
      r.fell = true;
      break;
    }
    if (out.transition_due) {
      if (phase == Phase::kSingleSupport) {
        const double err = std::hypot(foot[sw][0] - foot[st][0] - out.x_td_m, foot[sw][1] - foot[st][1] - out.y_td_m);
        r.max_landing_error_m = std::max(r.max_landing_error_m, std::max(err, std::abs(foot[sw][2])));
        r.max_touchdown_speed_mps = std::max(
            r.max_touchdown_speed_mps, std::sqrt(foot_v[sw][0] * foot_v[sw][0] + foot_v[sw][1] * foot_v[sw][1] +
                                                 foot_v[sw][2] * foot_v[sw][2]));
        r.min_swing_apex_m = std::min(r.min_swing_apex_m, apex);
        r.step_len_m.push_back(foot[sw][0] - foot[st][0]);
        r.step_width_m.push_back(std::abs(foot[sw][1] - foot[st][1]));
        r.step_time_s.push_back(t_phase);
        r.t_touchdown_s.push_back(t);
        foot[sw][2] = 0.0;
        for (double& v : foot_v[sw]) v = 0.0;
        stance = stance == Side::kLeft ? Side::kRight : Side::kLeft;
        phase = Phase::kDoubleSupport;
        ++r.steps;
      } else {
        r.ds_time_s.push_back(t_phase);
        phase = Phase::kSingleSupport;
        apex = 0.0;
      }
      t_phase = 0.0;
      pl.on_phase_change(phase, stance);
    }
  }
  r.t_end_s = t;
  return r;
}

double mean(const std::vector<double>& v, std::size_t from = 0) {
  double s = 0.0;
  for (std::size_t i = from; i < v.size(); ++i) s += v[i];
  return v.size() > from ? s / static_cast<double>(v.size() - from) : 0.0;
}
double max_of(const std::vector<double>& v, std::size_t from = 0) {
  double m = -1e9;
  for (std::size_t i = from; i < v.size(); ++i) m = std::max(m, v[i]);
  return m;
}
double min_of(const std::vector<double>& v, std::size_t from = 0) {
  double m = 1e9;
  for (std::size_t i = from; i < v.size(); ++i) m = std::min(m, v[i]);
  return m;
}
// Mean CoM speed over [t0, t1].
double speed(const WalkResult& r, double t0, double t1) {
  std::size_t i0 = 0, i1 = 0;
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    if (r.t_s[i] <= t0) i0 = i;
    if (r.t_s[i] <= t1) i1 = i;
  }
  return (r.com_x_m[i1] - r.com_x_m[i0]) / (r.t_s[i1] - r.t_s[i0]);
}

void report(const char* name, const WalkResult& r) {
  std::printf("%s: fell=%d t=%.2f s steps=%d speed(10-20 s)=%.3f m/s step length %.3f [%.3f, %.3f] m, width %.3f "
              "[%.3f, %.3f] m, single support %.3f [%.3f, %.3f] s, double support %.3f [%.3f, %.3f] s, landing "
              "error %.2g m, touchdown speed %.2g m/s, lowest apex %.3f m, CoP violations %d\n",
              name, r.fell ? 1 : 0, r.t_end_s, r.steps, r.t_end_s >= 20.0 ? speed(r, 10.0, 20.0) : 0.0,
              mean(r.step_len_m, 10), min_of(r.step_len_m, 10), max_of(r.step_len_m, 10), mean(r.step_width_m, 10),
              min_of(r.step_width_m, 10), max_of(r.step_width_m, 10), mean(r.step_time_s, 10),
              min_of(r.step_time_s, 10), max_of(r.step_time_s, 10), mean(r.ds_time_s, 10), min_of(r.ds_time_s, 10),
              max_of(r.ds_time_s, 10), r.max_landing_error_m, r.max_touchdown_speed_mps, r.min_swing_apex_m,
              r.cop_violations);
}

TEST(DcmWalk, WalksTwentySecondsAtHalfAMetrePerSecond) {
  DcmPlanner pl;
  const WalkResult r = walk(pl, 20.0, 0.5, {});
  report("nominal", r);
  ASSERT_FALSE(r.fell);
  EXPECT_EQ(r.cop_violations, 0);
  EXPECT_NEAR(speed(r, 10.0, 20.0), 0.5, 0.03);
  // Steady state: the nominal step (L = v (T + T_ds)) at the nominal times.
  const DcmConfig& c = pl.config();
  const double L = 0.5 * (c.step_time_nominal_s + c.double_support_s);
  ASSERT_GT(r.steps, 30);
  EXPECT_NEAR(mean(r.step_len_m, 20), L, 0.02);
  EXPECT_NEAR(mean(r.step_time_s, 20), c.step_time_nominal_s, 0.02);
  EXPECT_NEAR(mean(r.ds_time_s, 20), c.double_support_s, 0.01);
  EXPECT_NEAR(mean(r.step_width_m, 20), c.step_width_nominal_m, 0.02);
  EXPECT_LT(r.max_landing_error_m, 0.005);
  // The swing foot lands softly (the last cycle's held acceleration leaves a few cm/s).
  EXPECT_LT(r.max_touchdown_speed_mps, 0.1);
  EXPECT_GT(r.min_swing_apex_m, 0.8 * c.swing_height_m);
  EXPECT_GT(r.min_z_m, -1e-3);
}

// A push at 8.2 s (lateral) and at 14.1 s (forward); it must keep walking and be
// back near its speed 5 s later.
void expect_recovers(const std::vector<Push>& pushes, const char* name) {
  DcmPlanner pl;
  const WalkResult r = walk(pl, 20.0, 0.5, pushes);
  report(name, r);
  ASSERT_FALSE(r.fell) << name;
  EXPECT_EQ(r.cop_violations, 0) << name;
  EXPECT_NEAR(speed(r, 17.0, 20.0), 0.5, 0.05) << name;
  EXPECT_LT(r.max_landing_error_m, 0.01) << name;
}

TEST(DcmWalk, RecoversFromALateralAndAForwardPush) {
  // 0.4 m/s lateral (31 N s on 78 kg) in either direction, 0.6 m/s forward (47 N s).
  expect_recovers({{8.2, {0.0, 0.4}}, {14.1, {0.6, 0.0}}}, "push +y 0.4, +x 0.6");
  expect_recovers({{8.2, {0.0, -0.4}}, {14.1, {0.6, 0.0}}}, "push -y 0.4, +x 0.6");
  expect_recovers({{8.33, {0.0, 0.4}}, {14.3, {0.6, 0.0}}}, "push +y 0.4, +x 0.6 (other phase)");
}

TEST(DcmWalk, ATooLargePushIsAFall) {
  // The test can fail: the same walk with a push far beyond the step box falls.
  DcmPlanner pl;
  const WalkResult r = walk(pl, 20.0, 0.5, {{8.2, {0.0, 2.0}}});
  report("push +y 2.0", r);
  EXPECT_TRUE(r.fell);
}

}  // namespace
