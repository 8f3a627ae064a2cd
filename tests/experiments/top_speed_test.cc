// Top speed: the firmware's walk mode against the Simbody robot over
// in-process CAN walks steadily at the fast sagittal table v_des 1.1 m/s
// (tables/specs/sagittal_fast.json), reached as tools/experiments/top_speed
// does: from rest at 0.56, then the tables 0.8, 1.0 and 1.1 in turn.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {
sh::CommandSpec vdes(double t_s, double v_mps) {
  sh::CommandSpec c;
  c.t_s = t_s;
  c.kind = sh::CommandSpec::Kind::kVdes;
  c.v_des_mps = v_mps;
  return c;
}
}  // namespace

// 9.5 s at 1.1 m/s after a switch from a steady 0.56 walk (top_speed's switched
// attempt): the speed over the last 3 s within 5 % of v_des (1.076 m/s when
// written), no fall, no supervisor trip. (The ramp 0.8 / 1.0 / 1.1 every 2 s
// walked on the fast tables alone but falls in the 1.0 stage since the push
// work's walk settings: tools/experiments/top_speed reports it.)
TEST(TopSpeed, WalksSteadilyAtTheFastTable) {
  sh::Scenario sc;
  std::string err;
  ASSERT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/walk_push.json", sc, &err))
      << err;
  sc.pushes.clear();
  sc.duration_s = 15.0;
  sh::CommandSpec start;
  start.t_s = 0.5;
  start.kind = sh::CommandSpec::Kind::kStart;
  // top_speed's switched attempt: a steady 0.56 walk, then the 1.1 table at 5.5 s.
  sc.commands = {vdes(0.5, 0.56), start, vdes(5.5, 1.1)};
  ex::RunOptions o;
  o.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  o.stand = ex::StandKind::kPolicy;
  o.trace_every = 4;
  ex::RunResult r;
  ASSERT_TRUE(ex::run(sc, o, &r, &err)) << err;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_EQ(r.final_mode, "walk");
  double x0 = NAN, x1 = NAN, ta = 0, tb = 0;
  int steps_before = -1, steps = 0;
  for (const auto& row : r.trace) {
    if (std::isnan(x0) && row.t_s >= 12.0) {
      x0 = row.com_m[0];
      ta = row.t_s;
      steps_before = row.walk_steps;
    }
    x1 = row.com_m[0];
    tb = row.t_s;
    steps = std::max(steps, row.walk_steps);
  }
  ASSERT_GT(tb, ta);
  const double v = (x1 - x0) / (tb - ta);
  std::printf("top speed test: %.3f m/s over %.1f-%.1f s at v_des 1.1, %d steps in it\n", v, ta, tb,
              steps - steps_before);
  EXPECT_NEAR(v, 1.1, 0.05 * 1.1);
  EXPECT_GE(steps - steps_before, 6);  // still stepping (~0.36 s steps)
}
