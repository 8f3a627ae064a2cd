// Smoke tests of the experiment runner (tools/experiments/runner.h) at reduced
// size: the firmware cycle against the simulated robot over in-process CAN.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {
sh::Scenario standing_push(double impulse_Ns, double dir_deg, double duration_s = 3.0) {
  sh::Scenario sc;
  sh::PushSpec p;
  p.t_s = 1.0;
  p.duration_s = 0.1;
  const double f = impulse_Ns / p.duration_s, a = dir_deg * M_PI / 180.0;
  p.force_W_N = {f * std::cos(a), f * std::sin(a), 0.0};
  std::string err;
  EXPECT_TRUE(sh::loadScenario(std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/stand_push_forward.json",
                               sc, &err)) << err;
  sc.duration_s = duration_s;
  sc.pushes = {p};
  return sc;
}
ex::RunOptions options(ex::StandKind k) {
  ex::RunOptions o;
  o.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  o.stand = k;
  o.trace_every = 10;
  return o;
}
}  // namespace

// The whole chain runs: the firmware reaches stand through preflight and the
// torque-enable handshake over CAN, frames flow both ways, a small push is
// recovered without a step, and the trace is filled.
TEST(ExperimentRunner, StandingPolicyRecoversASmallPushOverCan) {
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(standing_push(5.0, 0.0), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.stand_is_adapter) << r.stand_controller;
  EXPECT_GE(r.first_stand_s, 0.0);
  EXPECT_GT(r.sim.frames_rx, 1000u);
  EXPECT_GT(r.sim.frames_tx, 1000u);
  ASSERT_EQ(r.sim.pushes.size(), 1u);
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_TRUE(r.recovered);
  EXPECT_FALSE(r.stepped) << r.max_foot_move_m;
  EXPECT_EQ(r.final_mode, "stand");
  ASSERT_GT(r.trace.size(), 50u);
  // The push shows in the ground truth: the CoM moved forward during it.
  double vmax = 0.0;
  for (const auto& row : r.trace) vmax = std::max(vmax, row.vcom_mps[0]);
  EXPECT_GT(vmax, 0.03);
}

// The runner can say "fell": a push far beyond any standing capture limit.
TEST(ExperimentRunner, AHugePushIsNotRecovered) {
  ex::RunResult r;
  std::string err;
  ASSERT_TRUE(ex::run(standing_push(120.0, 0.0), options(ex::StandKind::kPolicy), &r, &err)) << err;
  EXPECT_FALSE(r.recovered && !r.stepped);
}
