// The control path does not touch the heap: the firmware stack as the
// programs build it (assembly.h: the real FirmwareCycle, CanRobotIo, the stand
// controller over the standing policies and the walk controller over the ICS
// coordinator, with the logger on) against the simulated robot (simhost's
// SimSession over in-process CAN, lockstep), through every mode: preflight,
// stand, walk at two speeds, stop, e-stop, safe stop, reset. Every firmware
// cycle, and the cache warm-up before it (rt.warm_lead_us, ModeController::warm),
// runs under the allocation guard; the simulator's work is outside it.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

#include "alloc_guard.h"
#include "stride/drivers/bus_map.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/config.h"
#include "stride/firmware/log.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"

namespace fw = stride::firmware;
namespace sh = stride::simhost;
namespace drv = stride::drivers;

namespace {

// Walk from rest at 0.5 m/s, 0.3 m/s from 12 s, stop at 24 s; the test adds the
// e-stop once the robot stands again, and the reset once safe stop is over.
constexpr const char* kScenario = R"({
  "name": "alloc-walk", "duration_s": 35.0, "seed": 3,
  "initial": {"knee_rad": 0.3, "hold_until_torque": true},
  "commands": [{"t_s": 0.5, "cmd": "v_des", "v_mps": 0.5}, {"t_s": 0.5, "cmd": "start"},
               {"t_s": 12.0, "cmd": "v_des", "v_mps": 0.3}, {"t_s": 24.0, "cmd": "stop"}]
})";

struct Counts {
  std::uint64_t cycles = 0, allocations = 0, warm_allocations = 0;
  std::array<std::uint64_t, 5> in_mode{};  ///< cycles per fw::Mode
  int stand_entries = 0, walk_entries = 0, safe_stop_entries = 0, preflight_after_reset = 0;
  stride::core::supervisor::Reason safe_stop_reason = stride::core::supervisor::Reason::kNone;
};

}  // namespace

TEST(FirmwareAllocation, StandWalkStopAndSafeStopOnTheSimulatorWithoutHeap) {
  auto loaded = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
  ASSERT_TRUE(loaded.config) << loaded.error.message();
  fw::FirmwareConfig cfg = *loaded.config;
  cfg.log_path.clear();
  cfg.rt.warm_lead_us = 200;  // the real-time loop then warms the caches before each cycle: so does this one
  sh::Scenario sc;
  std::string err;
  ASSERT_TRUE(sh::parse_scenario(kScenario, "alloc-walk", sc, &err)) << err;

  fw::Logger logger(1024);
  ASSERT_TRUE(logger.start("", err)) << err;
  drv::InProcessBusPairs buses;
  for (const fw::BusConfig& b : cfg.buses) buses.add(b.name);
  sh::SimSession session(sc, drv::default_bus_map(), buses.robot());
  fw::StackOptions opt;
  opt.stand = fw::StandKind::kPolicy;
  opt.log = &logger;
  fw::FirmwareStack stack;
  ASSERT_EQ(stack.configure(cfg, buses.master(), opt), stride::core::Status::kOk) << stack.error();
  ASSERT_EQ(stack.activate(0), stride::core::Status::kOk) << stack.error();
  ASSERT_FALSE(stack.stand().is_adapter()) << stack.stand().name();
  ASSERT_FALSE(stack.walk().is_adapter()) << stack.walk().name();

  fw::FirmwareCycle& cycle = stack.cycle();
  fw::CycleTiming timing;
  Counts n;
  std::int64_t t_ns = 0;
  fw::Mode last = cycle.mode();
  bool estop_sent = false, reset_sent = false, fell_before_estop = false;
  std::int64_t t_stand_again_ns = -1;
  while (!session.finished() && !(reset_sent && cycle.mode() == fw::Mode::kPreflight)) {
    for (const sh::CommandSpec& c : session.take_due_commands()) {
      if (c.kind == sh::CommandSpec::Kind::kStart) (void)stack.command(fw::CommandKind::kStartWalking);
      if (c.kind == sh::CommandSpec::Kind::kStop) (void)stack.command(fw::CommandKind::kStop);
      if (c.kind == sh::CommandSpec::Kind::kVdes) (void)stack.command(fw::CommandKind::kSetVdes, c.v_des_mps);
    }
    {
      stride::test::AllocGuard guard;
      cycle.warm(t_ns);
      n.warm_allocations += guard.allocations();
      cycle.cycle(t_ns, timing);
      n.allocations += guard.allocations();
    }
    ++n.cycles;
    const fw::Mode m = cycle.mode();
    ++n.in_mode[static_cast<std::size_t>(m)];
    if (m != last) {
      n.stand_entries += m == fw::Mode::kStand ? 1 : 0;
      n.walk_entries += m == fw::Mode::kWalk ? 1 : 0;
      if (m == fw::Mode::kSafeStop) {
        ++n.safe_stop_entries;
        n.safe_stop_reason = cycle.supervisor().last_trip().verdict.reason;
      }
      n.preflight_after_reset += (m == fw::Mode::kPreflight && reset_sent) ? 1 : 0;
      if (m == fw::Mode::kStand && n.walk_entries > 0) t_stand_again_ns = t_ns;
      last = m;
    }
    // Back in stand after the walk: 1 s later the e-stop; once safe stop has ramped down, reset.
    if (!estop_sent && t_stand_again_ns >= 0 && t_ns - t_stand_again_ns >= 1'000'000'000) {
      fell_before_estop = session.summary().fell;
      stack.estop().store(true);
      estop_sent = true;
    }
    if (estop_sent && !reset_sent && m == fw::Mode::kSafeStop && cycle.status().safe_stop_scale <= 0.0) {
      stack.estop().store(false);
      (void)stack.command(fw::CommandKind::kReset);
      reset_sent = true;
    }
    session.poll();
    session.advance_period();
    t_ns += cfg.period_ns;
  }
  logger.stop();
  std::printf("%llu cycles (%llu walk, %llu stand), %d steps, log %llu written %llu dropped\n",
              static_cast<unsigned long long>(n.cycles),
              static_cast<unsigned long long>(n.in_mode[static_cast<std::size_t>(fw::Mode::kWalk)]),
              static_cast<unsigned long long>(n.in_mode[static_cast<std::size_t>(fw::Mode::kStand)]),
              stack.walk().telemetry().steps, static_cast<unsigned long long>(logger.written()),
              static_cast<unsigned long long>(logger.dropped()));

  EXPECT_EQ(n.allocations, 0u);
  EXPECT_EQ(n.warm_allocations, 0u);
  EXPECT_GE(n.cycles, 10000u);
  // Every mode was run for real: the robot stood, walked (stepping, without
  // falling or tripping), stopped into stand, was e-stopped, and came back to preflight.
  EXPECT_FALSE(fell_before_estop);
  EXPECT_EQ(n.walk_entries, 1);
  EXPECT_EQ(n.stand_entries, 2);
  EXPECT_EQ(n.safe_stop_entries, 1);
  EXPECT_EQ(n.preflight_after_reset, 1);
  EXPECT_GE(n.in_mode[static_cast<std::size_t>(fw::Mode::kWalk)], 6000u);
  EXPECT_GE(stack.walk().telemetry().steps, 20);
  EXPECT_EQ(n.safe_stop_reason, stride::core::supervisor::Reason::kEStop);
  // A record per cycle was pushed or counted as dropped; the writer never blocked the cycle.
  EXPECT_EQ(logger.written(), logger.ring().pushed());
  EXPECT_GE(logger.written() + logger.dropped(), n.cycles);
}
