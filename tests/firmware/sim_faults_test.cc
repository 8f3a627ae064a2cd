// Each supervisor cause through the SIMULATOR's fault injection: the firmware
// cycle (FirmwareCycle + CanRobotIo + the core stand chain) and simhost's
// SimSession (Simbody robot + emulated nodes + FaultyBus) in one process, in
// lockstep over in-process CAN buses: the firmware writes commands + SYNC,
// the session polls and advances one period, the firmware reads the answers.
// A cause injected by the scenario must end in safe stop with its reason, in
// the first cycle whose data shows it.
#include <gtest/gtest.h>

#include <string>

#include "sim_rig.h"

namespace fw = stride::firmware;
namespace sv = stride::core::supervisor;
namespace drv = stride::drivers;
namespace sh = stride::simhost;

namespace {

using stride::test::SimRig;

std::string scenario(const std::string& faults) {
  return R"({"name": "fw-fault", "duration_s": 4.0, "seed": 5, "faults": [)" + faults + "]}";
}

// The robot stands on the simulator without any fault for 1.5 s: the baseline
// every cause test relies on (no spurious trip).
TEST(SimFaults, StandsWithoutFault) {
  SimRig rig(scenario(""));
  EXPECT_EQ(rig.run_until_safe_stop(1.5), 0u)
      << sv::to_string(rig.cycle.supervisor().last_trip().verdict.reason) << " index "
      << int(rig.cycle.supervisor().last_trip().verdict.index) << " at cycle "
      << rig.cycle.supervisor().last_trip().cycle;
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand)
      << "preflight: " << sv::to_string(rig.cycle.last_preflight().reason) << " index "
      << int(rig.cycle.last_preflight().index) << " value " << rig.cycle.last_preflight().value << " rx "
      << rig.cycle.status().rx_frames << " rejected " << rig.cycle.status().rx_rejected;
  EXPECT_TRUE(rig.session->released());
  EXPECT_GT(rig.session->clock_s(), 1.0) << "world time " << rig.session->world().time_s();
}

TEST(SimFaults, SilentNodeIsStale) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.5, "type": "silent", "node": "L_KNEE"})"));
  ASSERT_GT(rig.run_until_safe_stop(2.0), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(v.index, 3);  // L_KNEE is node 4, slot 3 of the configuration
  // Past hold_cycles.drive it is held on while the robot stops into stand, up to stop_hold_cycles.drive.
  const double deadline_s = static_cast<double>(sv::stale_bound_ns(rig.cfg.limits, 3)) * 1e-9;
  EXPECT_GT(deadline_s, static_cast<double>(rig.cfg.limits.node_deadline_ns[3]) * 1e-9);
  EXPECT_GT(v.value, deadline_s);  // past its deadline
  EXPECT_LE(v.value,
            deadline_s + 2.5e-3 + 1e-9);  // ... by at most one period: tripped in the first cycle past it
}

TEST(SimFaults, DriveFaultEmergency) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.5, "type": "drive_fault", "node": "R_HIP_Z"})"));
  ASSERT_GT(rig.run_until_safe_stop(2.0), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeFault);
  EXPECT_EQ(v.index, 6);
}

TEST(SimFaults, SensorFaultPastTheHoldBoundIsStale) {
  // A sensor's fault is a dropout: its data is held up to the hold bound, then stale.
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.2, "type": "sensor_fault", "node": "IMU"})"));
  ASSERT_GT(rig.run_until_safe_stop(2.0), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(v.index, 12);
}

TEST(SimFaults, SimulatorSideBusOffMakesItsNodesStale) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.3, "type": "bus_off", "bus": 2})"));
  ASSERT_GT(rig.run_until_safe_stop(2.0), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(rig.cfg.nodes[v.index].bus, 2);
}

// A 50 ms bus-off on the simulator's side: its nodes are past their hold bound, within
// their stop bound: a controlled stop (standing already), no safe stop.
TEST(SimFaults, ShortSimulatorSideBusOffIsAControlledStop) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.05, "type": "bus_off", "bus": 2})"));
  EXPECT_EQ(rig.run_until_safe_stop(2.0), 0u)
      << sv::to_string(rig.cycle.supervisor().last_trip().verdict.reason);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  ASSERT_TRUE(rig.cycle.supervisor().stop_requested());
  const auto& d = rig.cycle.supervisor().stop_cause().verdict;
  EXPECT_EQ(d.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(rig.cfg.nodes[d.index].bus, 2);
}

TEST(SimFaults, FirmwareSideBusOff) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u);
  sh::BusFaults f;
  f.bus_off = true;
  rig.fw_fault[1]->set_faults(f);
  const std::uint64_t before = rig.cycle.cycles();
  rig.period();
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kSafeStop);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.reason, sv::Reason::kBusOff);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.index, 1);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().cycle, before + 1);
}

TEST(SimFaults, LossAndCorruptionAreStaleNotUndefined) {
  // 80 % loss on bus 0: some node misses its hold bound; corrupted frames are rejected and counted.
  SimRig rig(scenario(
      R"({"t_s": 1.0, "duration_s": 1.0, "type": "bus", "bus": 0, "loss_rate": 0.8, "corrupt_rate": 0.1})"));
  ASSERT_GT(rig.run_until_safe_stop(2.5), 0u);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.reason, sv::Reason::kNodeStale);
}

TEST(SimFaults, EStopDuringStand) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u);
  rig.stack.estop().store(true);
  rig.period();
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kSafeStop);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.reason, sv::Reason::kEStop);
}

TEST(SimFaults, AStalledSimulatorIsOverruns) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u);
  // The loop counts a missed simulator step as an overrun (run_lockstep does this on a
  // wait_step timeout); three in a row trip.
  for (int k = 1; k <= 3 && rig.cycle.mode() != fw::Mode::kSafeStop; ++k) {
    rig.timing.consecutive_overruns = static_cast<std::uint32_t>(k);
    rig.timing.overruns += 1;
    rig.period();
  }
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kSafeStop);
  EXPECT_EQ(rig.cycle.supervisor().last_trip().verdict.reason, sv::Reason::kOverruns);
}

TEST(SimFaults, HardPushEndsInSafeStop) {
  // 150 N s (1500 N for 0.1 s) forward at the torso: the robot is knocked over; the supervisor stops it on
  // the first limit it crosses (tilt, a joint limit or a torque limit).
  SimRig rig(R"({"name": "fw-push", "duration_s": 4.0, "seed": 5,
                "pushes": [{"t_s": 1.0, "duration_s": 0.1, "impulse_Ns": 150, "direction_deg": 0}]})");
  ASSERT_GT(rig.run_until_safe_stop(3.5), 0u);
  const auto r = rig.cycle.supervisor().last_trip().verdict.reason;
  EXPECT_TRUE(r == sv::Reason::kTilt || r == sv::Reason::kJointLimit || r == sv::Reason::kTorqueLimit ||
              r == sv::Reason::kOutOfRange)
      << sv::to_string(r);
}

}  // namespace
