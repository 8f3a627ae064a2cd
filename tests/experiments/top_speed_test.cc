// Top speed: the firmware's walk mode against the Simbody robot over
// in-process CAN walks steadily at the fast sagittal table v_des 1.1 m/s
// (tables/specs/sagittal_fast.json), switched to from a steady 0.56 walk at an
// instant drawn uniformly over one gait cycle (a table switch may come at any
// instant, so the test does not pick a lucky phase).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr std::uint64_t kSeed = 17;  // the test's own seed (not a campaign's)
constexpr int kInstants = 5;         // switch instants, an episode each
constexpr double kSettledS = 5.0;    // the 0.56 walk has settled by then
constexpr double kCycle056S = 1.0;   // the 0.56 table's gait period (top_speed.json)

// Instant i: 5 s plus a uniform draw over one gait cycle of the 0.56 walk,
// stratified (instant i uniform in the i-th fifth of the cycle, so that the few
// episodes cover every phase); splitmix64, 53-bit mantissa: the same everywhere.
double switch_instant_s(int i) {
  const double u = static_cast<double>(splitmix64(splitmix64(kSeed) ^ static_cast<std::uint64_t>(i)) >> 11) *
                   (1.0 / 9007199254740992.0);
  return kSettledS + (i + u) / kInstants * kCycle056S;
}
}  // namespace

class TopSpeed : public ::testing::TestWithParam<int> {};

// 15 s: from rest at 0.56, then the 1.1 table at the drawn instant (5-6 s). The
// speed over 12-15 s within 5 % of v_des (1.045-1.155 m/s: the thesis's 1.05),
// no fall, no supervisor trip, still stepping.
TEST_P(TopSpeed, WalksSteadilyAtTheFastTableAfterASwitchAtAnyInstant) {
  const double t_switch = switch_instant_s(GetParam());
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
  sc.commands = {vdes(0.5, 0.56), start, vdes(t_switch, 1.1)};
  ex::RunOptions o;
  o.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  o.stand = ex::StandKind::kPolicy;
  o.trace_every = 4;
  ex::RunResult r;
  ASSERT_TRUE(ex::run(sc, o, &r, &err)) << err;
  EXPECT_FALSE(r.sim.fell) << "switch at " << t_switch << " s: " << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << "switch at " << t_switch << " s: " << r.trip_reason;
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
  std::printf("top speed test: switch at %.3f s, %.3f m/s over %.1f-%.1f s at v_des 1.1, %d steps in it\n",
              t_switch, v, ta, tb, steps - steps_before);
  EXPECT_NEAR(v, 1.1, 0.05 * 1.1) << "switch at " << t_switch << " s";
  EXPECT_GE(steps - steps_before, 6) << "switch at " << t_switch << " s";  // still stepping (~0.32 s steps)
}

INSTANTIATE_TEST_SUITE_P(SwitchInstants, TopSpeed, ::testing::Range(0, kInstants));
