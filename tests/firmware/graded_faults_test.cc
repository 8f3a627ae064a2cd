// The graded fault responses (firmware/README.md, "Fault responses"), one test per row,
// through the simulator's fault injection (sim_rig.h: the firmware stack and simhost's
// SimSession in lockstep over in-process CAN buses).
// Each test stands the robot, injects its fault for a short time and checks the response:
// held and counted (no trip), rejected and counted (no trip), or safe stop with its reason.
#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

#include "sim_rig.h"
#include "stride/drivers/protocol.h"

namespace fw = stride::firmware;
namespace sv = stride::core::supervisor;
namespace drv = stride::drivers;
namespace sh = stride::simhost;

namespace {

using stride::test::SimRig;

std::string scenario(const std::string& faults) {
  return R"({"name": "fw-graded", "duration_s": 3.0, "seed": 11, "faults": [)" + faults + "]}";
}

std::uint32_t held_cycles(const SimRig& rig, int slot) {
  return rig.cycle.measurements().nodes[slot].held_cycles;
}
std::uint32_t rejected(const SimRig& rig, int slot) { return rig.cycle.measurements().nodes[slot].rejected; }

std::string trip_text(const SimRig& rig) {
  const auto& t = rig.cycle.supervisor().last_trip();
  return std::string(sv::to_string(t.verdict.reason)) + " index " + std::to_string(int(t.verdict.index)) +
         " value " + std::to_string(t.verdict.value) + " cycle " + std::to_string(t.cycle);
}

constexpr int kLKneeSlot = 3;  // L_KNEE is node 4, slot 3 of the configuration
constexpr int kImuSlot = 12;
constexpr int kLFootSlot = 13;

// Row "frame lost or late, within the hold bound": a drive silent for 2 cycles is held.
TEST(GradedFaults, DriveSilentWithinHoldBoundIsHeld) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.005, "type": "silent", "node": "L_KNEE"})"));
  ASSERT_EQ(rig.run_until_safe_stop(1.3), 0u) << trip_text(rig);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  EXPECT_GE(held_cycles(rig, kLKneeSlot), 2u);
}

// Rows "frame lost past the hold bound" and "past the stop bound": a controlled stop is
// asked for past the hold bound (standing already: the robot stands on), and the node is
// stale, safe stop, in the first cycle past the stop bound.
TEST(GradedFaults, DriveSilentPastHoldBoundIsStale) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.5, "type": "silent", "node": "L_KNEE"})"));
  ASSERT_GT(rig.run_until_safe_stop(1.5), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(v.index, kLKneeSlot);
  const double deadline_s = static_cast<double>(rig.cfg.limits.node_deadline_ns[kLKneeSlot]) * 1e-9;
  EXPECT_NEAR(deadline_s, (8 + 1.5) * 2.5e-3, 1e-9);  // hold_cycles.drive = 8
  const double stop_s = static_cast<double>(rig.cfg.limits.node_stop_deadline_ns[kLKneeSlot]) * 1e-9;
  EXPECT_NEAR(stop_s, (40 + 1.5) * 2.5e-3, 1e-9);  // stop_hold_cycles.drive = 40
  ASSERT_TRUE(rig.cycle.supervisor().stop_requested());
  EXPECT_EQ(rig.cycle.supervisor().stop_cause().verdict.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(rig.cycle.supervisor().stop_cause().verdict.index, kLKneeSlot);
  EXPECT_GT(rig.cycle.supervisor().stop_cause().verdict.value, deadline_s);
  EXPECT_LE(rig.cycle.supervisor().stop_cause().verdict.value, deadline_s + 2.5e-3 + 1e-9);
  EXPECT_GT(v.value, stop_s);
  EXPECT_LE(v.value, stop_s + 2.5e-3 + 1e-9);
}

// Rows "frame lost" and "drive command lost": 2 % loss on every bus (both directions at the
// firmware's endpoint) for 1 s: commands and answers are lost now and then, the drives hold
// their last command (cmd_timeout_syncs = 8) and the firmware holds the last sample.
TEST(GradedFaults, TwoPercentLossOnEveryBusIsHeld) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(0.8), 0u) << trip_text(rig);
  sh::BusFaults f;
  f.loss_rate = 0.02;
  for (auto& b : rig.fw_fault) b->set_faults(f);
  std::uint32_t held0 = 0;
  for (int k = 0; k < rig.cfg.limits.num_nodes; ++k) held0 += held_cycles(rig, k);
  EXPECT_EQ(rig.run_until_safe_stop(1.8), 0u) << trip_text(rig);
  std::uint32_t held1 = 0;
  for (int k = 0; k < rig.cfg.limits.num_nodes; ++k) held1 += held_cycles(rig, k);
  EXPECT_GT(held1, held0 + 20u);  // ~1 in 25 samples held over 400 cycles x 15 nodes
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
}

// Row "corruption that passes the CRC": corrupted values are rejected and counted, the
// robot keeps standing.
TEST(GradedFaults, UndetectedCorruptionIsRejectedAndCounted) {
  SimRig rig(
      scenario(R"({"t_s": 1.0, "duration_s": 0.5, "type": "bus", "bus": 0, "undetected_rate": 0.02})"));
  ASSERT_EQ(rig.run_until_safe_stop(1.6), 0u) << trip_text(rig);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  // Either the codec refuses the frame (rx_rejected) or the sample checks do (rx_implausible);
  // a flipped low bit that leaves a possible value is used as it is.
  EXPECT_GT(rig.cycle.status().rx_implausible + rig.cycle.status().rx_rejected, 0u)
      << "implausible " << rig.cycle.status().rx_implausible << " rejected "
      << rig.cycle.status().rx_rejected;
  EXPECT_GT(rig.session->bus(0).counters().rx_corrupted, 0u);
}

// Row "sensor dropout within the hold bound": an IMU sensor fault for 10 ms is a held dropout.
TEST(GradedFaults, ShortSensorDropoutIsHeld) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.01, "type": "sensor_fault", "node": "L_FOOT_FT"})"));
  ASSERT_EQ(rig.run_until_safe_stop(1.3), 0u) << trip_text(rig);
  EXPECT_EQ(rig.cycle.mode(), fw::Mode::kStand);
  EXPECT_GT(rejected(rig, kLFootSlot), 0u);
}

// Row "sensor dropout past the hold bound": stale, safe stop.
TEST(GradedFaults, LongSensorDropoutIsStale) {
  SimRig rig(scenario(R"({"t_s": 1.0, "duration_s": 0.2, "type": "sensor_fault", "node": "IMU"})"));
  ASSERT_GT(rig.run_until_safe_stop(1.5), 0u);
  const auto& v = rig.cycle.supervisor().last_trip().verdict;
  EXPECT_EQ(v.reason, sv::Reason::kNodeStale);
  EXPECT_EQ(v.index, kImuSlot);
}

// Rows "physically impossible value": a frame that follows the node's own answer to the
// same SYNC (so it is the one the firmware reads last) with an impossible value is
// rejected and counted; the robot keeps standing on the held sample.
void inject(SimRig& rig, int slot, const drv::CanFrame& f) {
  const drv::IoResult r = rig.sim_bus(rig.cfg.nodes[slot].bus).write(std::span<const drv::CanFrame>(&f, 1));
  ASSERT_EQ(r.count, 1u);
}

TEST(GradedFaults, JointJumpIsRejected) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u) << trip_text(rig);
  const int j = rig.cfg.nodes[kLKneeSlot].index;
  const auto& jc = rig.cfg.joints[j];
  const double q_rad = rig.cycle.measurements().q_rad[j];
  namespace proto = stride::drivers::proto;
  proto::JointState s;
  s.q_rad = jc.sign * (q_rad + 0.3) + jc.offset_rad;  // 0.3 rad in one period: 120 rad/s
  s.state = proto::DriveState::kTorque;
  s.sync_counter = rig.io.sync_counter();
  drv::CanFrame f;
  ASSERT_EQ(proto::encode(rig.cfg.nodes[kLKneeSlot].id, s, f), proto::EncodeError::kOk);
  inject(rig, kLKneeSlot, f);
  const std::uint32_t rej0 = rejected(rig, kLKneeSlot);
  rig.period();
  EXPECT_EQ(rejected(rig, kLKneeSlot), rej0 + 1);
  EXPECT_LT(std::fabs(rig.cycle.measurements().q_rad[j] - q_rad), 0.05);  // held, not the jump
  EXPECT_EQ(rig.run_until_safe_stop(1.2), 0u) << trip_text(rig);
}

TEST(GradedFaults, NonUnitQuaternionIsRejected) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u) << trip_text(rig);
  namespace proto = stride::drivers::proto;
  proto::ImuQuat q;
  drv::CanFrame f;
  ASSERT_EQ(proto::encode(q, f),
            proto::EncodeError::kOk);  // (1, 0, 0, 0); the encoder refuses a non-unit one
  // Halve w on the wire (little-endian int16): |q| = 0.5.
  const auto w = static_cast<std::int16_t>(f.data[0] | (f.data[1] << 8));
  const auto half = static_cast<std::uint16_t>(w / 2);
  f.data[0] = static_cast<std::uint8_t>(half & 0xFF);
  f.data[1] = static_cast<std::uint8_t>(half >> 8);
  inject(rig, kImuSlot, f);
  // The codec already refuses a non-unit quaternion (rx_rejected); the sample check is the
  // second line, for a decoder that does not (quat_plausible, unit test).
  const std::uint64_t rej0 = rejected(rig, kImuSlot) + rig.cycle.status().rx_rejected;
  rig.period();
  EXPECT_EQ(rejected(rig, kImuSlot) + rig.cycle.status().rx_rejected, rej0 + 1);
  const auto& m = rig.cycle.measurements().imu_quat_wxyz;
  EXPECT_NEAR(std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2] + m[3] * m[3]), 1.0, 0.01);
  EXPECT_EQ(rig.run_until_safe_stop(1.2), 0u) << trip_text(rig);
}

TEST(GradedFaults, FootForceStepBeyondTheWeightIsRejected) {
  SimRig rig(scenario(""));
  ASSERT_EQ(rig.run_until_safe_stop(1.0), 0u) << trip_text(rig);
  namespace proto = stride::drivers::proto;
  const double fz_N = rig.cycle.measurements().foot_force_N[0][2];
  proto::FootForce ff;
  ff.f_N = {0.0, 0.0, fz_N + 1000.0};
  ff.sync_counter = rig.io.sync_counter();
  drv::CanFrame f;
  ASSERT_EQ(proto::encode(rig.cfg.nodes[kLFootSlot].id, ff, f), proto::EncodeError::kOk);
  inject(rig, kLFootSlot, f);
  const std::uint32_t rej0 = rejected(rig, kLFootSlot);
  rig.period();
  EXPECT_EQ(rejected(rig, kLFootSlot), rej0 + 1);
  EXPECT_LT(std::fabs(rig.cycle.measurements().foot_force_N[0][2] - fz_N), 200.0);
  EXPECT_EQ(rig.run_until_safe_stop(1.2), 0u) << trip_text(rig);
}

}  // namespace
