// The walk controller is a deterministic function of what it is fed: a walk
// recorded against the Simbody robot (over in-process CAN, lockstep) and fed
// again to fresh controllers gives the recorded torques bit for bit, every step
// of every pass; and the check is sensitive (a changed gait setting differs).
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "alloc_guard.h"
#include "runner.h"
#include "stride/firmware/testing/walk_replay.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {
sh::Scenario walk_scenario(double duration_s) {
  sh::Scenario sc;
  std::string err;
  EXPECT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/walk_push.json", sc, &err))
      << err;
  sc.duration_s = duration_s;  // the push (after the 5th left lift-off) comes later: a plain walk from rest
  return sc;
}
// Runs the walk (firmware <-> CAN <-> Simbody, lockstep) with walk mode's
// controller wrapped in a recorder; returns the recording (its steps are
// self-contained: the wrapped controller is gone with the run).
std::unique_ptr<stride::firmware::WalkRecorder> record_walk(double duration_s, ex::RunResult* r) {
  ex::RunOptions opt;
  opt.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  opt.trace_every = 0;
  std::unique_ptr<stride::firmware::WalkRecorder> rec;
  opt.wrap_walk = [&](stride::firmware::ModeController& inner) -> stride::firmware::ModeController* {
    rec = std::make_unique<stride::firmware::WalkRecorder>(inner, 2000);
    return rec.get();
  };
  std::string err;
  EXPECT_TRUE(ex::run(walk_scenario(duration_s), opt, r, &err)) << err;
  return rec;
}
}  // namespace

TEST(WalkReplay, ARecordedWalkReplaysBitForBit) {
  ex::RunResult r;
  const auto rec = record_walk(4.0, &r);
  ASSERT_TRUE(rec);
  ASSERT_TRUE(rec->entered);
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_GT(rec->steps.size(), 1000u);  // walk mode from ~0.5 s

  const stride::firmware::ReplayResult same =
      stride::firmware::replay_walk(*rec, STRIDE_FW_DEFAULT_CONFIG, 2);
  ASSERT_TRUE(same.ok) << same.error;
  EXPECT_EQ(same.steps, 2 * rec->steps.size());
  EXPECT_EQ(same.mismatches, 0u);

  // Sensitivity: the same recording through a controller with a different gait
  // setting (no lift-off sooner than 0.3 s after touchdown) must differ.
  auto loaded = stride::firmware::load_config(STRIDE_FW_DEFAULT_CONFIG);
  ASSERT_TRUE(loaded.config);
  stride::firmware::WalkConfig changed = loaded.config->walk;
  changed.min_double_support_s = 0.3;
  const stride::firmware::ReplayResult other = stride::firmware::replay_walk(*rec, changed, 1);
  ASSERT_TRUE(other.ok) << other.error;
  EXPECT_GT(other.mismatches, 100u);
}

// ModeController::warm (the real-time loop's cache warm-up, rt.warm_lead_us):
// a dry step on a copy. Called before every step of a replayed walk it changes
// no torque of any step, and it does not touch the heap.
TEST(WalkReplay, WarmUpBeforeEachStepChangesNothing) {
  ex::RunResult r;
  const auto rec = record_walk(4.0, &r);
  ASSERT_TRUE(rec);
  ASSERT_GT(rec->steps.size(), 1000u);
  std::uint64_t warm_allocations = 0;
  std::size_t warmed = 0;
  const stride::firmware::ReplayResult res = stride::firmware::replay_walk(
      *rec, STRIDE_FW_DEFAULT_CONFIG, 1,
      [&](int, std::size_t, const std::function<void()>& run_warm, const std::function<void()>& run_step) {
        {
          stride::test::AllocGuard guard;
          run_warm();
          warm_allocations += guard.allocations();
        }
        ++warmed;
        run_step();
      });
  ASSERT_TRUE(res.ok) << res.error;
  EXPECT_EQ(warmed, rec->steps.size());
  EXPECT_EQ(res.mismatches, 0u);
  EXPECT_EQ(warm_allocations, 0u);
}
