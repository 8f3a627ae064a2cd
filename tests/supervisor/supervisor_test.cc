// The supervisor's pure checks: each cause trips with its reason and index,
// the priority order holds, a healthy robot never trips, and the latch holds.
#include "stride/core/supervisor/supervisor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "alloc_guard.h"

namespace sv = stride::core::supervisor;
using sv::Reason;

namespace {

constexpr std::int64_t kMs = 1'000'000;

sv::SupervisorLimits limits() {
  sv::SupervisorLimits l;
  l.num_nodes = 15;
  l.num_buses = 3;
  for (int n = 0; n < l.num_nodes; ++n) l.node_deadline_ns[n] = 10 * kMs;
  for (auto& j : l.joints) j = sv::JointLimits{-1.5, 1.5, 15.0, 200.0};
  return l;
}

// A healthy standing robot at t = 1 s, every node heard 2.5 ms ago.
sv::SupervisorInputs healthy() {
  sv::SupervisorInputs in;
  in.now_ns = 1000 * kMs;
  for (int n = 0; n < 15; ++n)
    in.nodes[n] = sv::NodeHealth{in.now_ns - 2'500'000, true, false, in.now_ns - 100'000'000, true};
  for (int j = 0; j < sv::kNumJoints; ++j) {
    in.q_rad[j] = 0.1 * (j % 3);
    in.qd_radps[j] = 0.01;
    in.tau_meas_Nm[j] = 10.0;
    in.tau_cmd_Nm[j] = 12.0;
  }
  in.imu_acc_mps2 = {0.0, 0.0, 9.81};
  in.foot_fz_N = {380.0, 385.0};
  return in;
}

}  // namespace

TEST(Supervisor, LimitsValidate) {
  EXPECT_EQ(sv::validate(limits()), stride::core::Status::kOk);
  auto l = limits();
  l.node_deadline_ns[3] = 0;
  EXPECT_EQ(sv::validate(l), stride::core::Status::kInvalidArgument);
  l = limits();
  l.joints[2].q_min_rad = 2.0;
  EXPECT_EQ(sv::validate(l), stride::core::Status::kInvalidArgument);
  l = limits();
  l.num_nodes = sv::kMaxNodes + 1;
  EXPECT_EQ(sv::validate(l), stride::core::Status::kInvalidArgument);
  l = limits();
  l.tau_meas_trip_factor = 0.9;  // would trip a drive below its own rating
  EXPECT_EQ(sv::validate(l), stride::core::Status::kInvalidArgument);
}

TEST(Supervisor, HealthyNeverTrips) {
  const auto v = sv::check(limits(), healthy());
  EXPECT_FALSE(v.tripped()) << sv::to_string(v.reason);
}

TEST(Supervisor, EStop) {
  auto in = healthy();
  in.estop = true;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kEStop);
}

TEST(Supervisor, BusOffNamesTheBus) {
  auto in = healthy();
  in.bus_off_mask = 1u << 2;
  const auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kBusOff);
  EXPECT_EQ(v.index, 2);
  // A bus the supervisor does not watch is ignored.
  in.bus_off_mask = 1u << 5;
  EXPECT_FALSE(sv::check(limits(), in).tripped());
}

TEST(Supervisor, StaleNodeAtItsDeadline) {
  auto l = limits();
  l.node_deadline_ns[7] = 5 * kMs;
  auto in = healthy();
  in.nodes[7].last_rx_ns = in.now_ns - 5 * kMs;  // exactly at the deadline: fine
  EXPECT_FALSE(sv::check(l, in).tripped());
  in.nodes[7].last_rx_ns = in.now_ns - 5 * kMs - 1;  // 1 ns past it: trips
  const auto v = sv::check(l, in);
  EXPECT_EQ(v.reason, Reason::kNodeStale);
  EXPECT_EQ(v.index, 7);
  EXPECT_NEAR(v.value, 5e-3, 1e-8);
}

TEST(Supervisor, MissingNode) {
  auto in = healthy();
  in.nodes[14].seen = false;
  const auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kNodeStale);
  EXPECT_EQ(v.index, 14);
}

TEST(Supervisor, NodeEmergency) {
  auto in = healthy();
  in.nodes[4].emcy = true;
  const auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kNodeFault);
  EXPECT_EQ(v.index, 4);
}

TEST(Supervisor, NonFiniteEveryChannel) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int j = 0; j < sv::kNumJoints; ++j) {
    auto in = healthy();
    in.q_rad[j] = nan;
    auto v = sv::check(limits(), in);
    EXPECT_EQ(v.reason, Reason::kNonFinite);
    EXPECT_EQ(v.index, sv::kChJointQ + j);
    in = healthy();
    in.qd_radps[j] = inf;
    EXPECT_EQ(sv::check(limits(), in).index, sv::kChJointQd + j);
    in = healthy();
    in.tau_meas_Nm[j] = -inf;
    EXPECT_EQ(sv::check(limits(), in).index, sv::kChJointTau + j);
    in = healthy();
    in.tau_cmd_Nm[j] = nan;
    v = sv::check(limits(), in);
    EXPECT_EQ(v.reason, Reason::kNonFinite);
    EXPECT_EQ(v.index, sv::kChTauCmd + j);
  }
  auto in = healthy();
  in.imu_quat_wxyz[2] = nan;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuQuat);
  in = healthy();
  in.imu_gyro_radps[1] = nan;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuGyro);
  in = healthy();
  in.imu_acc_mps2[0] = inf;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuAcc);
  in = healthy();
  in.foot_fz_N[1] = nan;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChFootForce + 1);
}

TEST(Supervisor, CommandsIgnoredWhenNotCommanding) {
  auto in = healthy();
  in.tau_cmd_Nm[3] = std::numeric_limits<double>::quiet_NaN();
  in.check_commands = false;
  EXPECT_FALSE(sv::check(limits(), in).tripped());
}

TEST(Supervisor, OutOfRange) {
  auto in = healthy();
  in.qd_radps[5] = -15.1;
  auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kOutOfRange);
  EXPECT_EQ(v.index, sv::kChJointQd + 5);
  in = healthy();
  in.imu_quat_wxyz = {0.5, 0.0, 0.0, 0.0};
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuQuat);
  in = healthy();
  in.imu_gyro_radps[2] = 25.0;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuGyro);
  in = healthy();
  in.imu_acc_mps2[1] = -200.0;
  EXPECT_EQ(sv::check(limits(), in).index, sv::kChImuAcc);
  in = healthy();
  in.foot_fz_N[0] = -150.0;
  v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kOutOfRange);
  EXPECT_EQ(v.index, sv::kChFootForce + 0);
}

TEST(Supervisor, JointLimit) {
  for (int j = 0; j < sv::kNumJoints; ++j) {
    auto in = healthy();
    in.q_rad[j] = (j % 2) ? 1.51 : -1.51;
    const auto v = sv::check(limits(), in);
    EXPECT_EQ(v.reason, Reason::kJointLimit);
    EXPECT_EQ(v.index, j);
  }
}

TEST(Supervisor, TorqueLimitMeasuredAndCommanded) {
  auto in = healthy();
  in.tau_meas_Nm[9] = 201.0;  // a drive at its 200 N m rating plus sensing noise: no trip
  EXPECT_FALSE(sv::check(limits(), in).tripped());
  in.tau_meas_Nm[9] = 220.5;  // beyond 1.1 x 200
  auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kTorqueLimit);
  EXPECT_EQ(v.index, 9);
  in = healthy();
  in.tau_cmd_Nm[1] = 290.0;  // below 1.5 x 200: clamped by the firmware, no trip
  EXPECT_FALSE(sv::check(limits(), in).tripped());
  in.tau_cmd_Nm[1] = -301.0;
  v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kTorqueLimit);
  EXPECT_EQ(v.index, 1);
}

TEST(Supervisor, Tilt) {
  auto in = healthy();
  const double a = 0.9;  // rad about x, above the 0.785 default
  in.imu_quat_wxyz = {std::cos(a / 2), std::sin(a / 2), 0.0, 0.0};
  auto v = sv::check(limits(), in);
  EXPECT_EQ(v.reason, Reason::kTilt);
  EXPECT_NEAR(v.value, a, 1e-9);
  in.check_tilt = false;
  EXPECT_FALSE(sv::check(limits(), in).tripped());
}

TEST(Supervisor, Overruns) {
  auto in = healthy();
  in.consecutive_overruns = 2;
  EXPECT_FALSE(sv::check(limits(), in).tripped());
  in.consecutive_overruns = 3;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kOverruns);
}

TEST(Supervisor, PriorityOrder) {
  auto in = healthy();
  in.consecutive_overruns = 10;
  in.q_rad[0] = 3.0;
  in.nodes[2].seen = false;
  in.bus_off_mask = 1;
  in.estop = true;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kEStop);
  in.estop = false;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kBusOff);
  in.bus_off_mask = 0;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kNodeStale);
  in.nodes[2].seen = true;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kJointLimit);
  in.q_rad[0] = 0.0;
  EXPECT_EQ(sv::check(limits(), in).reason, Reason::kOverruns);
}

TEST(Supervisor, PreflightChecksTables) {
  EXPECT_FALSE(sv::preflight(limits(), healthy(), stride::core::Status::kOk).tripped());
  const auto v = sv::preflight(limits(), healthy(), stride::core::Status::kBadChecksum);
  EXPECT_EQ(v.reason, Reason::kPreflight);
  EXPECT_EQ(v.index, static_cast<int>(stride::core::Status::kBadChecksum));
  auto in = healthy();
  in.nodes[12].seen = false;
  EXPECT_EQ(sv::preflight(limits(), in, stride::core::Status::kOk).reason, Reason::kNodeStale);
}

TEST(Supervisor, PreflightNeedsHeartbeats) {
  auto in = healthy();
  in.nodes[3].heartbeat_seen = false;
  auto v = sv::preflight(limits(), in, stride::core::Status::kOk);
  EXPECT_EQ(v.reason, Reason::kNodeStale);
  EXPECT_EQ(v.index, 3);
  in = healthy();
  in.nodes[9].last_heartbeat_ns = in.now_ns - 600'000'000;  // older than the 0.5 s default
  v = sv::preflight(limits(), in, stride::core::Status::kOk);
  EXPECT_EQ(v.reason, Reason::kNodeStale);
  EXPECT_EQ(v.index, 9);
  // Heartbeats are a preflight matter only: the running check ignores them.
  EXPECT_FALSE(sv::check(limits(), in).tripped());
}

TEST(Supervisor, LatchesFirstTrip) {
  sv::Supervisor s(limits());
  auto in = healthy();
  EXPECT_FALSE(s.update(in, 1).tripped());
  in.q_rad[4] = 2.0;
  in.now_ns += 2'500'000;
  EXPECT_EQ(s.update(in, 2).reason, Reason::kJointLimit);
  in.q_rad[4] = 0.0;
  in.estop = true;
  EXPECT_EQ(s.update(in, 3).reason, Reason::kJointLimit);  // the first cause stays recorded
  EXPECT_TRUE(s.tripped());
  EXPECT_EQ(s.last_trip().cycle, 2u);
  EXPECT_EQ(s.last_trip().verdict.index, 4);
  s.reset();
  EXPECT_FALSE(s.tripped());
  EXPECT_EQ(s.update(in, 4).reason, Reason::kEStop);
}

// Graded staleness: past the hold deadline but within the stop bound is a controlled stop
// (degraded(), no trip); past the stop bound it is a trip, as without a stop bound.
TEST(ControlledStop, StaleWithinTheStopBoundAllowsStanding) {
  auto l = limits();
  l.node_stop_deadline_ns[12] = 100 * kMs;  // the IMU slot: graded
  auto in = healthy();
  in.nodes[12].last_rx_ns = in.now_ns - 40 * kMs;  // past its 10 ms deadline, within 100 ms
  EXPECT_FALSE(sv::check(l, in).tripped());
  const sv::Verdict d = sv::degraded(l, in);
  EXPECT_EQ(d.reason, Reason::kNodeStale);
  EXPECT_EQ(d.index, 12);
  EXPECT_NEAR(d.value, 0.040, 1e-9);
  // The same age on an ungraded node (a drive here) is a trip, and no controlled stop.
  auto in2 = healthy();
  in2.nodes[3].last_rx_ns = in2.now_ns - 40 * kMs;
  EXPECT_EQ(sv::check(l, in2).reason, Reason::kNodeStale);
  EXPECT_FALSE(sv::degraded(l, in2).tripped());
  // Past the stop bound: a trip, not a controlled stop.
  in.nodes[12].last_rx_ns = in.now_ns - 101 * kMs;
  EXPECT_EQ(sv::check(l, in).reason, Reason::kNodeStale);
  EXPECT_FALSE(sv::degraded(l, in).tripped());
  // Fresh: neither.
  EXPECT_FALSE(sv::degraded(l, healthy()).tripped());
}

// What makes standing impossible stays a trip whatever the stop bounds say.
TEST(ControlledStop, SafeStopStaysForWhatMakesStandingImpossible) {
  auto l = limits();
  for (int n = 0; n < l.num_nodes; ++n) l.node_stop_deadline_ns[n] = 100 * kMs;
  auto in = healthy();
  in.nodes[12].last_rx_ns = in.now_ns - 40 * kMs;  // a controlled stop is due...
  in.estop = true;                                 // ...but the e-stop trips
  sv::Supervisor s(l);
  EXPECT_EQ(s.update(in, 1).reason, Reason::kEStop);
  EXPECT_FALSE(s.stop_requested());
  in = healthy();
  in.nodes[5].emcy = true;
  EXPECT_EQ(sv::check(l, in).reason, Reason::kNodeFault);
  in = healthy();
  in.nodes[5].seen = false;  // never seen: no sample to hold
  EXPECT_EQ(sv::check(l, in).reason, Reason::kNodeStale);
  EXPECT_FALSE(sv::degraded(l, in).tripped());
}

// The Supervisor latches the first controlled-stop cause (a node that recovers leaves it
// latched: the stop goes on into stand) until clear_stop().
TEST(ControlledStop, LatchedUntilCleared) {
  auto l = limits();
  l.node_stop_deadline_ns[13] = 100 * kMs;
  sv::Supervisor s(l);
  auto in = healthy();
  EXPECT_FALSE(s.update(in, 1).tripped());
  EXPECT_FALSE(s.stop_requested());
  in.now_ns += 30 * kMs;  // the foot node (slot 13) silent 32.5 ms, the others fresh
  for (int n = 0; n < 15; ++n)
    if (n != 13) in.nodes[n].last_rx_ns = in.now_ns - 2'500'000;
  EXPECT_FALSE(s.update(in, 2).tripped());
  ASSERT_TRUE(s.stop_requested());
  EXPECT_EQ(s.stop_cause().verdict.reason, Reason::kNodeStale);
  EXPECT_EQ(s.stop_cause().verdict.index, 13);
  EXPECT_EQ(s.stop_cause().cycle, 2u);
  in.now_ns += 2'500'000;
  for (int n = 0; n < 15; ++n) in.nodes[n].last_rx_ns = in.now_ns;  // recovered
  EXPECT_FALSE(s.update(in, 3).tripped());
  EXPECT_TRUE(s.stop_requested());
  s.clear_stop();
  EXPECT_FALSE(s.update(in, 4).tripped());
  EXPECT_FALSE(s.stop_requested());
}

// A node whose samples are held in a large share of the cycles, each within the hold bound
// (a persistently lossy bus), asks for a controlled stop; a 2 % loss does not.
TEST(ControlledStop, PersistentlyLossyNode) {
  auto run = [](int held_every) {
    auto l = limits();
    l.held_fraction_stop = 0.25;
    l.held_fraction_tau_s = 0.5;
    sv::Supervisor s(l);
    auto in = healthy();
    std::uint32_t held = 0;
    for (int k = 0; k < 800; ++k) {  // 2 s at 400 Hz
      in.now_ns += 2'500'000;
      const bool lost = k % held_every == 0;
      for (int n = 0; n < 15; ++n) {
        if (n == 7 && lost) continue;  // node 7 holds its last sample this cycle
        in.nodes[n].last_rx_ns = in.now_ns;
      }
      if (lost) in.nodes[7].held_cycles = ++held;
      EXPECT_FALSE(s.update(in, static_cast<std::uint64_t>(k)).tripped());
      // A second update in the same cycle does not advance the average.
      EXPECT_FALSE(s.update(in, static_cast<std::uint64_t>(k)).tripped());
    }
    return s;
  };
  const sv::Supervisor lossy = run(2);  // every second sample lost
  ASSERT_TRUE(lossy.stop_requested());
  EXPECT_EQ(lossy.stop_cause().verdict.reason, Reason::kNodeLossy);
  EXPECT_EQ(lossy.stop_cause().verdict.index, 7);
  EXPECT_GT(lossy.held_fraction(7), 0.4);
  const sv::Supervisor light = run(50);  // 2 %
  EXPECT_FALSE(light.stop_requested());
  EXPECT_LT(light.held_fraction(7), 0.1);
}

TEST(Supervisor, NoHeap) {
  sv::Supervisor s(limits());
  auto in = healthy();
  stride::test::AllocGuard guard;
  for (int i = 0; i < 10000; ++i) {
    in.now_ns += 2'500'000;
    for (int n = 0; n < 15; ++n) in.nodes[n].last_rx_ns = in.now_ns;
    (void)s.update(in, static_cast<std::uint64_t>(i));
  }
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_FALSE(s.tripped());
}

namespace {

// Sample plausibility: what is rejected (held, counted) instead of being acted on.
TEST(SamplePlausibility, JointJumpBeyondItsVelocityLimit) {
  const sv::SupervisorLimits l = limits();
  const double dt = 2.5e-3;
  const double step_max = l.joints[0].qd_max_radps * dt + l.joint_jump_margin_rad;
  const sv::JointSample prev{0.3, 0.0, 0.0};
  EXPECT_TRUE(sv::joint_sample_plausible(l, 0, prev, {0.3 + 0.9 * step_max, 1.0, 10.0}, dt));
  EXPECT_FALSE(sv::joint_sample_plausible(l, 0, prev, {0.3 + 1.1 * step_max, 1.0, 10.0}, dt));
  // Two periods since the last accepted sample allow twice the motion.
  EXPECT_TRUE(sv::joint_sample_plausible(l, 0, prev, {0.3 + 1.1 * step_max, 1.0, 10.0}, 2 * dt));
  // Velocity or torque beyond the limits are the supervisor's (a trip), not a rejection; non-finite is
  // rejected.
  EXPECT_TRUE(sv::joint_sample_plausible(l, 0, prev, {0.3, l.joints[0].qd_max_radps * 1.01, 0.0}, dt));
  EXPECT_FALSE(sv::joint_sample_plausible(l, 0, prev, {std::nan(""), 0.0, 0.0}, dt));
  EXPECT_FALSE(sv::joint_sample_plausible(l, sv::kNumJoints, prev, prev, dt));
  // A second sample consistent with the rejected one confirms it (a real fast motion).
  const sv::JointSample far{0.3 + 2 * step_max, 0.0, 0.0};
  EXPECT_TRUE(sv::joint_sample_confirms(l, 0, far, {far.q_rad + 0.5 * step_max, 0.0, 0.0}, dt));
  EXPECT_FALSE(sv::joint_sample_confirms(l, 0, far, prev, dt));
}

TEST(SamplePlausibility, NonUnitQuaternion) {
  const sv::SupervisorLimits l = limits();
  EXPECT_TRUE(sv::quat_plausible(l, {1.0, 0.0, 0.0, 0.0}));
  EXPECT_TRUE(sv::quat_plausible(l, {std::sqrt(0.5), 0.0, std::sqrt(0.5), 0.0}));
  EXPECT_FALSE(sv::quat_plausible(l, {1.0 + 2 * l.quat_norm_tol, 0.0, 0.0, 0.0}));
  EXPECT_FALSE(sv::quat_plausible(l, {0.0, 0.0, 0.0, 0.0}));
  EXPECT_FALSE(sv::quat_plausible(l, {std::numeric_limits<double>::infinity(), 0.0, 0.0, 0.0}));
}

TEST(SamplePlausibility, FootForceStepBeyondTheRobotsWeight) {
  const sv::SupervisorLimits l = limits();
  EXPECT_NEAR(l.foot_force_step_max_N, 78.0 * 9.81, 0.1);
  EXPECT_TRUE(sv::foot_sample_plausible(l, 0.0, 700.0));
  EXPECT_FALSE(sv::foot_sample_plausible(l, 0.0, 800.0));
  EXPECT_FALSE(sv::foot_sample_plausible(l, 400.0, l.foot_force_max_N + 1.0));
  EXPECT_FALSE(sv::foot_sample_plausible(l, 0.0, std::nan("")));
  EXPECT_TRUE(sv::foot_sample_confirms(l, 1200.0, 1250.0));
  EXPECT_FALSE(sv::foot_sample_confirms(l, 1200.0, 300.0));
}

TEST(SamplePlausibility, ImuRanges) {
  const sv::SupervisorLimits l = limits();
  EXPECT_TRUE(sv::imu_sample_plausible(l, {0.1, 0.2, 0.3}, {0.0, 0.0, 9.81}));
  EXPECT_FALSE(sv::imu_sample_plausible(l, {l.gyro_max_radps * 1.01, 0.0, 0.0}, {0.0, 0.0, 9.81}));
  EXPECT_FALSE(sv::imu_sample_plausible(l, {0.0, 0.0, 0.0}, {0.0, 0.0, l.acc_max_mps2 * 1.01}));
  EXPECT_FALSE(sv::validate([] {
                 auto x = limits();
                 x.foot_force_step_max_N = 0.0;
                 return x;
               }()) == stride::core::Status::kOk);
}

}  // namespace
