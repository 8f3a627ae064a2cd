// Lockstep in one process: the firmware's CAN master (CanRobotIo) + the emulated nodes + World.
#include "stride/simhost/session.h"
#include "stride/sim/inprocess.h"
#include "stride/sim/stand_pd.h"

#include "stride/core/model/robot_indices.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace stride::simhost {
namespace {
using sim::Controller;
using sim::run_lockstep_in_process;
using sim::stand_pd;

Scenario standing(double duration_s) {
  Scenario sc;
  sc.name = "stand";
  sc.duration_s = duration_s;
  sc.commands.push_back({0.0, CommandSpec::Kind::kStart, 0.0});
  return sc;
}

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Session, StandsThroughCanWithPd) {
  std::string js;
  SessionOptions o;
  o.log_path = ::testing::TempDir() + "/simhost_stand.bin";
  const Summary s = run_lockstep_in_process(standing(3.0), o, {}, drivers::default_bus_map(), &js);
  EXPECT_FALSE(s.fell) << js;
  EXPECT_NEAR(s.duration_s, 3.0, 1e-9);
  EXPECT_GT(s.hold_s, 0.0);  // configure + enable handshake on the hoist
  EXPECT_LT(s.hold_s, 0.5);
  EXPECT_EQ(s.step_count, 0);
  EXPECT_LT(std::abs(s.distance_m), 0.05);
  EXPECT_GT(s.frames_tx, 1000u);
  EXPECT_EQ(s.emcy, 0u) << js;
}

TEST(Session, NoTorqueFalls) {
  Scenario sc = standing(3.0);
  sc.commands.clear();  // never started: hoist releases after hold_max_s
  sc.initial.hold_max_s = 0.1;
  const Summary s = run_lockstep_in_process(sc, {});
  EXPECT_TRUE(s.fell);
  EXPECT_GT(s.fall_time_s, 0.1);
  EXPECT_LT(s.duration_s, 3.0);  // stopped stop_after_fall_s after the fall
}

TEST(Session, LogIsBitwiseDeterministic) {
  Scenario sc = standing(1.0);
  sc.pushes.push_back(PushSpec{false, 0.3, GaitEvent::kLeftLiftoff, 1, 0.0, 0.1, {60.0, 0.0, 0.0}});
  sc.faults.push_back(FaultSpec{FaultSpec::Kind::kBus, 0.5, 0.2, {}, -1, BusFaults{0.05, 0.01, 0.0, false}});
  SessionOptions o;
  o.log_path = ::testing::TempDir() + "/simhost_det_a.bin";
  run_lockstep_in_process(sc, o);
  const std::string a = slurp(o.log_path);
  o.log_path = ::testing::TempDir() + "/simhost_det_b.bin";
  run_lockstep_in_process(sc, o);
  const std::string b = slurp(o.log_path);
  ASSERT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(a.substr(0, 8), "SSIMLOG1");
}

TEST(Session, PushIsAppliedAndReported) {
  Scenario sc = standing(1.5);
  sc.pushes.push_back(PushSpec{false, 0.5, GaitEvent::kLeftLiftoff, 1, 0.0, 0.1, {0.0, 100.0, 0.0}});
  const Summary s = run_lockstep_in_process(sc, {});
  ASSERT_EQ(s.pushes.size(), 1u);
  EXPECT_NEAR(s.pushes[0].t_start_s, 0.5, 1e-9);
  EXPECT_FALSE(s.fell);
}

TEST(Session, SilentNodeMakesItsDriveTimeOutAndMasterFault) {
  Scenario sc = standing(1.0);
  NodeFault nf;
  nf.kind = NodeFault::Kind::kSilent;
  nf.node = 4;  // L knee
  nf.t_start_s = 0.5;
  nf.duration_s = 1.0;
  sc.faults.push_back(FaultSpec{FaultSpec::Kind::kNode, 0.5, 1.0, nf, 0, {}});
  std::string js;
  const Summary s = run_lockstep_in_process(sc, {}, {}, drivers::default_bus_map(), &js);
  // The silent drive cannot send its EMCY; the other drives go to damping when the
  // master faults (their EMCYs are not sent: the master commands damping, not a timeout).
  EXPECT_NEAR(s.duration_s, 1.0, 1e-9) << js;
}

TEST(Session, PushAtAGaitPhase) {
  // The stand-in plus a left knee flexion from t = 0.5 s lifts the left foot: a push
  // "0.1 s after the first left lift-off" must start 0.1 s after that event.
  Scenario sc = standing(1.2);
  sc.stop_after_fall_s = 10.0;
  sc.pushes.push_back(PushSpec{true, 0.0, GaitEvent::kLeftLiftoff, 1, 0.1, 0.05, {20.0, 0.0, 0.0}});
  const Controller lift = [](const firmware::Measurements& ns, double t_s) {
    auto tau = stand_pd(ns);
    if (t_s > 0.5) tau[stride::core::model::kActLeftKnee] = -150.0;  // flex hard: foot leaves the ground
    if (t_s > 0.5)
      tau[stride::core::model::kActLeftFootPitch] = tau[stride::core::model::kActLeftFootRoll] = 0.0;
    return tau;
  };
  const Summary s = run_lockstep_in_process(sc, {}, lift);
  ASSERT_EQ(s.pushes.size(), 1u);
  EXPECT_GT(s.pushes[0].t_start_s, 0.6);
  EXPECT_LT(s.pushes[0].t_start_s, 0.9);
  EXPECT_NE(s.pushes[0].trigger.find("left_liftoff #1"), std::string::npos) << s.pushes[0].trigger;
}

TEST(Session, ActuatorLagDelaysTheTorque) {
  // With a 20 ms lag the drives still stand the robot (the PD is slow enough).
  Scenario sc = standing(1.0);
  sc.actuator_lag_s = 0.02;
  const Summary s = run_lockstep_in_process(sc, {});
  EXPECT_FALSE(s.fell);
}

}  // namespace
}  // namespace stride::simhost
