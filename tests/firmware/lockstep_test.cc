// The lockstep loop: each cycle waits until every node has answered the last
// SYNC (its counter), runs at simulated time k * period, and a robot that stops
// answering is counted as overruns and ends in safe stop.
#include <gtest/gtest.h>

#include <thread>

#include "rig.h"
#include "stride/firmware/rt.h"

namespace fw = stride::firmware;
namespace sv = stride::core::supervisor;

namespace {
// Answers SYNCs from another thread, as the simulator process would.
struct Responder {
  explicit Responder(stride::test::FakeRobot& r)
      : robot(r), th([this] {
          while (!done.load()) {
            const bool readable = robot.robot_bus(0).wait_readable(1'000'000);
            if (!mute.load() && budget.load() != 0) {
              robot.step();
              if (readable && budget.load() > 0) budget.fetch_sub(1);
            }
          }
        }) {}
  ~Responder() {
    done.store(true);
    th.join();
  }
  stride::test::FakeRobot& robot;
  std::atomic<bool> done{false};
  std::atomic<bool> mute{false};
  std::atomic<int> budget{-1};  ///< steps left to answer before going silent (-1 = unlimited)
  std::thread th;
};
}  // namespace

TEST(Lockstep, EveryCycleWaitsForTheRobotsAnswer) {
  stride::test::Rig rig;
  Responder resp(rig.robot);
  std::atomic<bool> stop{false};
  const fw::LoopStats st =
      fw::run_lockstep(rig.cycle, rig.io, rig.cfg.period_ns, stop, 400, 500'000'000, nullptr);
  EXPECT_EQ(st.cycles, 400u);
  EXPECT_EQ(st.overruns, 0u);  // every step completed (a missing answer would time out and count)
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  EXPECT_FALSE(rig.cycle.supervisor().tripped());
  // Simulated time: the status carries the last cycle's time, (400 - 1) periods.
  EXPECT_EQ(rig.cycle.status().t_ns, 399 * rig.cfg.period_ns);
}

TEST(Lockstep, ASilentSimulatorEndsInSafeStop) {
  stride::test::Rig rig;
  Responder resp(rig.robot);
  std::atomic<bool> stop{false};
  (void)fw::run_lockstep(rig.cycle, rig.io, rig.cfg.period_ns, stop, 200, 500'000'000, nullptr);
  ASSERT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  resp.mute.store(true);
  const fw::LoopStats st =
      fw::run_lockstep(rig.cycle, rig.io, rig.cfg.period_ns, stop, 5, 2'000'000, nullptr);
  EXPECT_GE(st.overruns, 3u);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kSafeStop);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.reason, sv::Reason::kOverruns);
}

TEST(Lockstep, ASimulatorThatStopsSteppingEndsTheLoop) {
  stride::test::Rig rig;
  Responder resp(rig.robot);
  resp.budget.store(200);  // the simulator answers 200 steps, then stops (its scenario ended)
  std::atomic<bool> stop{false};
  // 2000 cycles asked, but the clock is gone after 4 timeouts in a row: the loop ends there.
  const fw::LoopStats st =
      fw::run_lockstep(rig.cycle, rig.io, rig.cfg.period_ns, stop, 2000, 2'000'000, nullptr, 4);
  EXPECT_TRUE(st.clock_lost);
  EXPECT_LE(st.cycles, 210u);
  EXPECT_EQ(st.max_consecutive_overruns, 4u);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kSafeStop);
}
