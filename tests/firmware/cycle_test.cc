// The firmware cycle over in-process CAN against the fake robot (lockstep in
// the test thread): modes, preflight, operator commands, calibration, each
// supervisor cause reaching safe stop within one cycle with its reason, and the
// safe-stop ramp. (No heap on the control path, with the real controllers on the
// simulated robot: alloc_sim_test.cc.)
//
// The supervisor causes are injected through the fake robot / fake bus here;
// the same causes through simhost's fault injection are in
// tests/firmware/sim_faults_test.cc.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "rig.h"

namespace fw = stride::firmware;
namespace sv = stride::core::supervisor;
namespace proto = stride::drivers::proto;
using fw::Mode;
using stride::test::Rig;

TEST(FirmwareCycle, BootPreflightStand) {
  Rig rig;
  EXPECT_EQ(rig.cycle.mode(), Mode::kBoot);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  EXPECT_FALSE(rig.cycle.last_commands().torque_enable);
  // Preflight must pass continuously for preflight_s (0.25 s = 100 cycles) before torque.
  rig.run(50);
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  for (int j = 0; j < 12; ++j) EXPECT_EQ(rig.robot.control[j], proto::JointControl::kDisable);
  ASSERT_TRUE(rig.run_until(Mode::kStand, 200));
  EXPECT_GE(rig.cycle.cycles(), 100u);
  rig.run(3);
  EXPECT_TRUE(rig.cycle.last_commands().torque_enable);
  for (int j = 0; j < 12; ++j) {
    EXPECT_EQ(rig.robot.drive[j], proto::DriveState::kTorque) << j;  // enable handshake done
  }
  EXPECT_FALSE(rig.cycle.supervisor().tripped());
  EXPECT_EQ(rig.status.read().mode, Mode::kStand);
}

TEST(FirmwareCycle, PreflightRefusesANodeWithoutHeartbeat) {
  Rig rig;
  rig.robot.no_heartbeat[5] = true;
  rig.run(400);
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  EXPECT_EQ(rig.cycle.last_preflight().reason, sv::Reason::kNodeStale);
  EXPECT_EQ(rig.cycle.last_preflight().index, 5);
  for (int j = 0; j < 12; ++j) EXPECT_EQ(rig.robot.drive[j], proto::DriveState::kDisabled);
}

TEST(FirmwareCycle, PreflightRefusesInsaneSensors) {
  Rig rig;
  rig.robot.fz[1] = -500.0;
  rig.run(400);
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  EXPECT_EQ(rig.cycle.last_preflight().reason, sv::Reason::kOutOfRange);
  EXPECT_EQ(rig.cycle.last_preflight().index, sv::kChFootForce + 1);
  rig.robot.fz[1] = 380.0;  // fixed: preflight passes, the robot stands
  EXPECT_TRUE(rig.run_until(Mode::kStand, 200));
}

TEST(FirmwareCycle, PreflightRefusesBadTables) {
  auto cfg = stride::test::default_config();
  Rig rig(cfg);
  fw::CycleResources res;
  res.io = &rig.io;
  res.stand = &rig.stand;
  res.tables_status = stride::core::Status::kBadChecksum;
  ASSERT_EQ(rig.cycle.configure(rig.cfg, res), stride::core::Status::kOk);
  ASSERT_EQ(rig.cycle.activate(rig.t_ns), stride::core::Status::kOk);
  rig.run(400);
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  EXPECT_EQ(rig.cycle.last_preflight().reason, sv::Reason::kPreflight);
}

TEST(FirmwareCycle, OperatorCommands) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.command(fw::CommandKind::kStartWalking);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kWalk);
  rig.command(fw::CommandKind::kSetVdes, 0.25);
  rig.run();
  EXPECT_DOUBLE_EQ(rig.cycle.v_des_mps(), 0.25);
  rig.command(fw::CommandKind::kSetVdes, 5.0);  // clamped to v_des_max_mps
  rig.run();
  EXPECT_DOUBLE_EQ(rig.cycle.v_des_mps(), 1.2);
  rig.command(fw::CommandKind::kStop);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kStand);
  rig.command(fw::CommandKind::kReset);  // ignored outside safe stop
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kStand);
}

// Stop from walk waits for the walk controller (it slows down and ends in
// double support first): the mode stays walk until stopped(), then stand.
TEST(FirmwareCycle, StopWaitsForTheWalkControllerToFinish) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.command(fw::CommandKind::kStartWalking);
  rig.run();
  ASSERT_EQ(rig.cycle.mode(), Mode::kWalk);
  rig.walk.stop_done = false;
  rig.command(fw::CommandKind::kStop);
  rig.run(10);
  EXPECT_TRUE(rig.walk.stop_requested);
  EXPECT_EQ(rig.cycle.mode(), Mode::kWalk);
  rig.walk.stop_done = true;
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kStand);
}

TEST(FirmwareCycle, CalibrationOffsetsAndSigns) {
  auto cfg = stride::test::default_config();
  cfg.joints[3].sign = -1.0;
  cfg.joints[3].offset_rad = 0.3;
  Rig rig(cfg);
  rig.robot.q_raw[3] = 0.05;
  rig.robot.qd_raw[3] = 0.5;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  EXPECT_NEAR(rig.cycle.measurements().q_rad[3], -(0.05 - 0.3), 1e-4);
  EXPECT_NEAR(rig.cycle.measurements().qd_radps[3], -0.5, 1e-3);
  // The stand adapter damps the (calibrated) velocity: command = -kd * qd_cal = +30 N m;
  // on the wire it is sign * tau = -30 N m.
  rig.run(2);
  const double tau_cal = rig.cycle.last_commands().tau_Nm[3];
  EXPECT_GT(tau_cal, 0.0);
  EXPECT_NEAR(rig.robot.tau_cmd[3], -tau_cal, 0.05);
}

TEST(FirmwareCycle, MalformedFramesAreCountedNotFatal) {
  Rig rig;
  rig.robot.send_corrupt = true;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.run(20);
  EXPECT_EQ(rig.cycle.mode(), Mode::kStand);
  EXPECT_GT(rig.cycle.status().rx_rejected, 20u);
}

// ---- each supervisor cause: safe stop within one cycle, reason recorded -----

struct Cause {
  const char* name;
  std::function<void(Rig&)> inject;  // applied before the robot's answer to the last SYNC is read
  sv::Reason reason;
  int index;
  // An impossible sample is rejected (held) once; the next one that confirms it is real and trips.
  int confirm_cycles = 0;
};

class SupervisorCause : public ::testing::TestWithParam<Cause> {};

TEST_P(SupervisorCause, SafeStopInTheSameCycle) {
  const Cause& c = GetParam();
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.command(fw::CommandKind::kStartWalking);
  rig.walk.out.fill(5.0);
  rig.run(10);
  ASSERT_EQ(rig.cycle.mode(), Mode::kWalk);
  // One cycle reads the robot's last answer and sends SYNC; the fault is injected before the
  // robot answers that SYNC; the next cycle is the first to see it and must stop in it.
  rig.cycle.cycle(rig.t_ns, rig.timing);
  rig.t_ns += rig.cfg.period_ns;
  c.inject(rig);
  rig.robot.step();
  const std::uint64_t before = rig.cycle.cycles();
  rig.cycle.cycle(rig.t_ns, rig.timing);
  for (int k = 0; k < c.confirm_cycles; ++k) {
    EXPECT_EQ(rig.cycle.mode(), Mode::kWalk)
        << c.name << ": a single impossible sample is rejected, not acted on";
    rig.t_ns += rig.cfg.period_ns;
    rig.robot.step();
    rig.cycle.cycle(rig.t_ns, rig.timing);
  }
  EXPECT_EQ(rig.cycle.mode(), Mode::kSafeStop) << c.name;
  const auto& trip = rig.cycle.supervisor().last_trip();
  EXPECT_EQ(trip.verdict.reason, c.reason) << c.name << ": " << sv::to_string(trip.verdict.reason);
  if (c.index >= 0) {
    EXPECT_EQ(trip.verdict.index, c.index) << c.name;
  }
  EXPECT_EQ(trip.cycle, before + 1 + static_cast<std::uint64_t>(c.confirm_cycles)) << c.name;
  // The torque written in that same cycle is already the safe-stop torque (ramp starts at
  // the last command sent; never more than it).
  for (int j = 0; j < 12; ++j)
    EXPECT_LE(std::fabs(rig.cycle.last_commands().tau_Nm[j]), 5.0 + 1e-9) << c.name;
  EXPECT_EQ(rig.status.read().trip_reason, static_cast<std::uint8_t>(c.reason));
}

INSTANTIATE_TEST_SUITE_P(
    AllCauses, SupervisorCause,
    ::testing::Values(
        Cause{"estop_command", [](Rig& r) { r.command(fw::CommandKind::kEStop); }, sv::Reason::kEStop, -1},
        Cause{"estop_flag", [](Rig& r) { r.estop.store(true); }, sv::Reason::kEStop, -1},
        Cause{"bus_off", [](Rig& r) { r.robot.bus(2).off = true; }, sv::Reason::kBusOff, 2},
        Cause{"node_emcy", [](Rig& r) { r.robot.emcy_node = 7; }, sv::Reason::kNodeFault, 6},
        Cause{"joint_limit", [](Rig& r) { r.robot.q_raw[1] = 1.2; }, sv::Reason::kJointLimit, 1, 1},
        Cause{"torque_limit_measured",
              [](Rig& r) {
                r.robot.tau_override[5] = true;
                r.robot.tau_meas[5] = 340.0;  // beyond 1.1 x 300
              },
              sv::Reason::kTorqueLimit, 5},
        Cause{"torque_limit_commanded", [](Rig& r) { r.walk.out[2] = 400.0; }, sv::Reason::kTorqueLimit, 2},
        Cause{"non_finite_command", [](Rig& r) { r.walk.out[4] = std::numeric_limits<double>::quiet_NaN(); },
              sv::Reason::kNonFinite, sv::kChTauCmd + 4},
        Cause{"out_of_range_gyro", [](Rig& r) { r.robot.gyro[1] = 25.0; }, sv::Reason::kOutOfRange,
              sv::kChImuGyro, 1},
        Cause{"out_of_range_velocity", [](Rig& r) { r.robot.qd_raw[9] = 16.0; }, sv::Reason::kOutOfRange,
              sv::kChJointQd + 9},
        Cause{"tilt",
              [](Rig& r) {
                r.robot.quat = {std::cos(0.45), std::sin(0.45), 0.0, 0.0};
              },
              sv::Reason::kTilt, -1},
        Cause{"overruns", [](Rig& r) { r.timing.consecutive_overruns = 3; }, sv::Reason::kOverruns, -1},
        Cause{"controller_fault", [](Rig& r) { r.walk.status = stride::core::Status::kInfeasible; },
              sv::Reason::kControllerFault, -1}),
    [](const ::testing::TestParamInfo<Cause>& i) { return std::string(i.param.name); });

TEST(FirmwareCycle, StaleNodeTripsAtItsDeadlineExactly) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.run(5);
  // The IMU (slot 12) stops answering. It was last read in the cycle at t_last; its samples
  // are held 8 cycles (hold_cycles.imu, deadline 23.75 ms), so t_last + 25 ms is the first
  // past it: a controlled stop is asked for (standing already: the robot stands on). Past
  // stop_hold_cycles.imu (60 cycles, 153.75 ms), t_last + 155 ms trips.
  rig.cycle.cycle(rig.t_ns, rig.timing);  // reads the IMU's last answer
  rig.t_ns += rig.cfg.period_ns;
  const std::uint64_t last_fresh = rig.cycle.cycles();
  rig.robot.silent[12] = true;
  rig.robot.step();
  for (int k = 1; k <= 9; ++k) {
    rig.run();
    EXPECT_EQ(rig.cycle.mode(), Mode::kStand) << "cycle " << k;
    EXPECT_FALSE(rig.cycle.supervisor().stop_requested()) << "cycle " << k;
  }
  for (int k = 10; k <= 61; ++k) {
    rig.run();
    EXPECT_EQ(rig.cycle.mode(), Mode::kStand) << "cycle " << k;
  }
  const auto& stop = rig.cycle.supervisor().stop_cause();
  EXPECT_TRUE(rig.cycle.supervisor().stop_requested());
  EXPECT_EQ(stop.verdict.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(stop.verdict.index, 12);
  EXPECT_EQ(stop.cycle, last_fresh + 10);
  EXPECT_NEAR(stop.verdict.value, 25e-3, 1e-9);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kSafeStop);
  const auto& trip = rig.cycle.supervisor().last_trip();
  EXPECT_EQ(trip.verdict.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(trip.verdict.index, 12);
  EXPECT_EQ(trip.cycle, last_fresh + 62);
  EXPECT_NEAR(trip.verdict.value, 155e-3, 1e-9);
}

// A node past its hold bound while walking: the walk controller is asked to stop (it
// finishes its step and slows down), the mode goes to stand once it has stopped; the
// node's return does not undo it, and walking can be started again.
TEST(FirmwareCycle, StaleNodeWhileWalkingIsAControlledStopIntoStand) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.command(fw::CommandKind::kStartWalking);
  rig.run();
  ASSERT_EQ(rig.cycle.mode(), Mode::kWalk);
  rig.walk.stop_done = false;
  rig.robot.silent[13] = true;  // the left foot sensor
  rig.run(12);                  // 25 ms past its last answer: past its hold bound
  EXPECT_EQ(rig.cycle.mode(), Mode::kWalk);
  EXPECT_TRUE(rig.walk.stop_requested);
  ASSERT_TRUE(rig.cycle.supervisor().stop_requested());
  EXPECT_EQ(rig.cycle.supervisor().stop_cause().verdict.index, 13);
  rig.robot.silent[13] = false;  // back within its stop bound
  rig.run(20);
  EXPECT_EQ(rig.cycle.mode(), Mode::kWalk);  // still finishing the step
  rig.walk.stop_done = true;
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kStand);
  EXPECT_FALSE(rig.cycle.supervisor().tripped());
  rig.walk.stop_requested = false;
  rig.command(fw::CommandKind::kStartWalking);
  rig.run(5);
  EXPECT_EQ(rig.cycle.mode(), Mode::kWalk);
  EXPECT_FALSE(rig.cycle.supervisor().stop_requested());
  EXPECT_FALSE(rig.walk.stop_requested);
}

TEST(FirmwareCycle, SafeStopRampsDownThenDamps) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.command(fw::CommandKind::kStartWalking);
  rig.walk.out.fill(40.0);
  rig.run(5);
  rig.command(fw::CommandKind::kEStop);
  rig.run();
  ASSERT_EQ(rig.cycle.mode(), Mode::kSafeStop);
  double prev = 1e9;
  const int ramp_cycles = static_cast<int>(rig.cfg.safe_stop_ramp_s / 2.5e-3);
  for (int k = 0; k < ramp_cycles - 1; ++k) {
    const double s = rig.cycle.status().safe_stop_scale;
    EXPECT_LE(s, prev + 1e-12);
    prev = s;
    EXPECT_NEAR(rig.cycle.last_commands().tau_Nm[0], 40.0 * s, 1e-6);  // qd = 0: no damping term
    EXPECT_TRUE(rig.cycle.last_commands().torque_enable);
    rig.run();
  }
  rig.run(3);
  EXPECT_FALSE(rig.cycle.last_commands().torque_enable);
  for (int j = 0; j < 12; ++j) EXPECT_EQ(rig.cycle.last_commands().tau_Nm[j], 0.0);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kSafeStop);  // latched
  // Reset: back to preflight, and standing again once it passes.
  rig.estop.store(false);
  rig.command(fw::CommandKind::kReset);
  rig.run();
  EXPECT_EQ(rig.cycle.mode(), Mode::kPreflight);
  EXPECT_FALSE(rig.cycle.supervisor().tripped());
  EXPECT_TRUE(rig.run_until(Mode::kStand, 300));
}

TEST(FirmwareCycle, SafeStopDampsMovingJoints) {
  Rig rig;
  ASSERT_TRUE(rig.run_until(Mode::kStand));
  rig.robot.qd_raw[1] = 2.0;
  rig.run(2);
  rig.command(fw::CommandKind::kEStop);
  rig.run();
  ASSERT_EQ(rig.cycle.mode(), Mode::kSafeStop);
  rig.run(40);  // 0.1 s into the 0.5 s ramp
  const double s = rig.cycle.status().safe_stop_scale;
  EXPECT_GT(s, 0.5);
  // Damping opposes the motion (the trip torque itself is the stand adapter's damping, also negative).
  EXPECT_LT(rig.cycle.last_commands().tau_Nm[1], -0.5 * rig.cfg.joints[1].safe_kd_Nms_per_rad * 2.0 * s);
}
