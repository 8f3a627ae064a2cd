// The DCM planner walking a LIPM point mass in closed loop (lipm_walk.h): from
// standing, 20 s at 0.5 m/s, then the same with a lateral and a forward push.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "lipm_walk.h"

namespace {
using namespace stride::test;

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
  std::printf(
      "%s: fell=%d t=%.2f s steps=%d speed(10-20 s)=%.3f m/s step length %.3f [%.3f, %.3f] m, width %.3f "
      "[%.3f, %.3f] m, single support %.3f [%.3f, %.3f] s, double support %.3f [%.3f, %.3f] s, landing "
      "error %.2g m, touchdown speed %.2g m/s, lowest apex %.3f m, CoP violations %d\n",
      name, r.fell ? 1 : 0, r.t_end_s, r.steps, r.t_end_s >= 20.0 ? speed(r, 10.0, 20.0) : 0.0,
      mean(r.step_len_m, 10), min_of(r.step_len_m, 10), max_of(r.step_len_m, 10), mean(r.step_width_m, 10),
      min_of(r.step_width_m, 10), max_of(r.step_width_m, 10), mean(r.step_time_s, 10),
      min_of(r.step_time_s, 10), max_of(r.step_time_s, 10), mean(r.ds_time_s, 10), min_of(r.ds_time_s, 10),
      max_of(r.ds_time_s, 10), r.max_landing_error_m, r.max_touchdown_speed_mps, r.min_swing_apex_m,
      r.cop_violations);
}

// On its exact model the nominal gait needs no calibration: the shipped
// nominal_speed_gain (for the robot's early touchdowns) and the nominal speed's
// rate limit off, the rest at the defaults.
DcmConfig model_config() {
  DcmConfig c;
  c.nominal_speed_gain = 1.0;
  c.nominal_speed_rate_mps2 = 0.0;
  return c;
}

TEST(DcmWalk, WalksTwentySecondsAtHalfAMetrePerSecond) {
  DcmPlanner pl(model_config());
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

// A lateral push at 8 s + phase and a forward push at 14 s + phase; it must keep
// walking, the CoP within the support, and be back near its speed by 17-20 s.
bool recovers(const std::vector<Push>& pushes, const char* name, bool print) {
  DcmPlanner pl(model_config());
  const WalkResult r = walk(pl, 20.0, 0.5, pushes);
  if (print) report(name, r);
  EXPECT_FALSE(r.fell) << name;
  EXPECT_EQ(r.cop_violations, 0) << name;
  if (r.fell) return false;
  EXPECT_NEAR(speed(r, 17.0, 20.0), 0.5, 0.05) << name;
  // Not asserted: the landing error. A forward push early in a swing moves the
  // target farther than the swing foot can go at swing_max_accel_mps2 in the
  // shortened step; it lands up to 0.16 m short of the plan, and recovers.
  return true;
}

TEST(DcmWalk, RecoversFromALateralAndAForwardPush) {
  // 0.3 m/s lateral (23 N s on 78 kg), either direction, then 0.6 m/s forward
  // (47 N s), each at 16 instants over one stride (two steps, 1.012 s).
  const double stride_s = 1.012;
  int episodes = 0;
  for (int dir = -1; dir <= 1; dir += 2) {
    for (int k = 0; k < 16; ++k) {
      const double phase_s = k * stride_s / 16.0;
      char name[64];
      std::snprintf(name, sizeof name, "push y %+.1f at 8+%.3f s, x +0.6 at 14+%.3f s", 0.3 * dir, phase_s,
                    phase_s);
      ASSERT_TRUE(
          recovers({{8.0 + phase_s, {0.0, 0.3 * dir}}, {14.0 + phase_s, {0.6, 0.0}}}, name, k % 4 == 1))
          << name;
      ++episodes;
    }
  }
  EXPECT_EQ(episodes, 32);
}

// The shipped defaults on the model: the walk settles at nominal_speed_gain v_des
// (on the robot, whose steps end early, that gain brings the speed back to v_des).
TEST(DcmWalk, ShippedDefaultsWalkAtTheGainedSpeed) {
  DcmPlanner pl;
  const DcmConfig& c = pl.config();
  ASSERT_GT(c.nominal_speed_rate_mps2, 0.0);
  const WalkResult r = walk(pl, 20.0, 0.5, {});
  report("defaults", r);
  ASSERT_FALSE(r.fell);
  EXPECT_EQ(r.cop_violations, 0);
  EXPECT_NEAR(speed(r, 10.0, 20.0), c.nominal_speed_gain * 0.5, 0.03);
  EXPECT_NEAR(pl.diagnostics().v_nominal_mps, 0.5, 1e-12);
}

TEST(DcmWalk, ATooLargePushIsAFall) {
  // The test can fail: the same walk with a push far beyond the step box falls.
  DcmPlanner pl(model_config());
  const WalkResult r = walk(pl, 20.0, 0.5, {{8.2, {0.0, 2.0}}});
  report("push +y 2.0", r);
  EXPECT_TRUE(r.fell);
}

}  // namespace
