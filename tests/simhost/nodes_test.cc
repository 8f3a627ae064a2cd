// The emulated CAN nodes, driven frame by frame from a hand-written master over an
// in-process bus (one bus carrying every node), checked against drivers/protocol.h.
#include "stride/simhost/nodes.h"

#include <gtest/gtest.h>

#include <map>

#include "alloc_guard.h"
#include "stride/core/model/robot_indices.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/tables/constants.h"

namespace stride::simhost {
namespace {

using namespace stride::drivers;
using namespace stride::drivers::proto;
namespace cm = stride::core::model;

BusMap oneBus() {
  BusMap m = default_bus_map();
  m.num_buses = 1;
  for (auto& b : m.bus_of_node) b = 0;
  return m;
}

class NodesTest : public ::testing::Test {
 protected:
  NodesTest() : hub("t", 8192, false), master(hub.attach("master")), sim(hub.attach("sim")) {
    CanBus* p[1] = {sim.get()};
    nodes = std::make_unique<NodeEmulator>(world, oneBus(), std::span<CanBus* const>(p, 1));
  }
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> out;
    std::array<CanFrame, 64> buf;
    for (;;) {
      const IoResult r = master->read(buf);
      out.insert(out.end(), buf.begin(), buf.begin() + r.count);
      if (r.count < buf.size()) break;
    }
    return out;
  }
  void send(const CanFrame& f) { ASSERT_EQ(master->write(std::span<const CanFrame>(&f, 1)).count, 1u); }
  void nmt(NmtCommand c) {
    CanFrame f;
    ASSERT_EQ(encode(Nmt{c, 0}, f), EncodeError::kOk);
    send(f);
  }
  void sync(std::uint8_t c) {
    CanFrame f;
    ASSERT_EQ(encode(Sync{c}, f), EncodeError::kOk);
    send(f);
  }
  void command(int joint, JointControl ctl, double tau, std::uint8_t counter) {
    JointCommand jc;
    jc.control = ctl;
    jc.tau_Nm = tau;
    jc.sync_counter = counter;
    CanFrame f;
    ASSERT_EQ(encode(joint_node(joint), jc, f), EncodeError::kOk);
    send(f);
  }
  void configureAll(double tau_max) {
    for (int j = 0; j < kNumJoints; ++j) {
      JointConfig c;
      c.tau_max_Nm = tau_max;
      c.kd_safe_Nmspr = 10.0;
      c.cmd_timeout_syncs = 2;
      c.config_id = 0x1234;
      CanFrame f;
      ASSERT_EQ(encode(joint_node(j), c, false, f), EncodeError::kOk);
      send(f);
    }
  }
  // Map of decoded messages of the last drain, by kind and node.
  std::map<std::pair<MsgKind, int>, Message> decodeAll(const std::vector<CanFrame>& frames) {
    std::map<std::pair<MsgKind, int>, Message> r;
    for (const CanFrame& f : frames) {
      Message m;
      EXPECT_EQ(decode(f, m), DecodeError::kOk) << std::hex << f.id;
      r[{m.id.kind, m.id.node}] = m;
    }
    return r;
  }
  // Brings every drive to kTorque (config, start, enable, torque) over cycles 1..3.
  std::uint8_t enableAll() {
    configureAll(200.0);
    nmt(NmtCommand::kStart);
    nodes->poll();
    drain();
    for (int j = 0; j < kNumJoints; ++j) command(j, JointControl::kEnableRequest, 0.0, 1);
    sync(1);
    nodes->poll();
    for (int j = 0; j < kNumJoints; ++j) command(j, JointControl::kTorque, 0.0, 2);
    sync(2);
    nodes->poll();
    drain();
    return 2;
  }

  World world;
  InProcessHub hub;
  std::unique_ptr<InProcessBus> master, sim;
  std::unique_ptr<NodeEmulator> nodes;
};

TEST_F(NodesTest, BootHeartbeatsThenPreOperationalAndNoPdoBeforeStart) {
  nodes->boot();
  auto m = decodeAll(drain());
  int hb = 0;
  for (auto& [k, msg] : m)
    if (k.first == MsgKind::kHeartbeat) {
      ++hb;
      EXPECT_EQ(msg.heartbeat.state, NmtState::kBootUp);
    }
  EXPECT_EQ(hb, kNumNodes);
  sync(1);
  nodes->poll();
  EXPECT_TRUE(drain().empty());  // pre-operational: no cyclic PDOs
}

TEST_F(NodesTest, EveryNodeAnswersSyncWithItsCounter) {
  nmt(NmtCommand::kStart);
  sync(7);
  EXPECT_EQ(nodes->poll(), 1);
  auto frames = drain();
  EXPECT_EQ(frames.size(), static_cast<std::size_t>(kNumJoints + 3 + 2 * 2));
  auto m = decodeAll(frames);
  for (int j = 0; j < kNumJoints; ++j) {
    const JointState& s = m.at({MsgKind::kJointState, joint_node(j)}).joint_state;
    EXPECT_EQ(s.sync_counter, 7);
    EXPECT_EQ(s.state, DriveState::kDisabled);
  }
  // The standing pose's knee angle, to the protocol's resolution.
  EXPECT_NEAR(m.at({MsgKind::kJointState, joint_node(cm::kActLeftKnee)}).joint_state.q_rad, 0.3, 1e-4);
  const ImuAccel& a = m.at({MsgKind::kImuAccel, kImuNode}).imu_accel;
  // Unpowered at t = 0 the knees start to buckle: less than g, exactly what the truth says.
  EXPECT_NEAR(a.f_I_mps2[2], world.truth().f_T_imu_mps2[2], kScaleAccel_mps2);
  EXPECT_GT(a.f_I_mps2[2], 1.0);
  EXPECT_EQ(a.sync_counter, 7);
  const FootForce& fl = m.at({MsgKind::kFootForce, kFootLeftNode}).foot_force;
  EXPECT_NEAR(fl.f_N[2], 0.5 * stride::tables::kMass_kg * stride::tables::kGravity_mps2, 2.0);
  EXPECT_TRUE(fl.status & kFootContact);
  // The same counter again (a second bus) does not count as a new period; a jump counts 3.
  sync(7);
  EXPECT_EQ(nodes->poll(), 0);
  drain();
  sync(10);
  EXPECT_EQ(nodes->poll(), 3);
}

TEST_F(NodesTest, ConfigIsEchoedAndTorqueNeedsTheHandshake) {
  configureAll(200.0);
  nodes->poll();
  auto m = decodeAll(drain());
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& c = m.at({MsgKind::kJointConfigAck, joint_node(j)}).joint_config;
    EXPECT_EQ(c.config_id, 0x1234);
  }
  nmt(NmtCommand::kStart);
  command(0, JointControl::kTorque, 50.0, 1);  // not enabled yet: rejected with an EMCY
  sync(1);
  nodes->poll();
  m = decodeAll(drain());
  EXPECT_EQ(m.at({MsgKind::kEmcy, joint_node(0)}).emcy.code, EmcyCode::kCommandRejected);
  EXPECT_EQ(nodes->drive_state(0), DriveState::kDisabled);
  EXPECT_EQ(nodes->torque_applied()[0], 0.0);
}

TEST_F(NodesTest, CommandTakesEffectAtTheSyncItNames) {
  std::uint8_t c = enableAll();
  EXPECT_EQ(nodes->drive_state(cm::kActLeftKnee), DriveState::kTorque);
  // A command for SYNC c+2 sent before SYNC c+1 is not applied at c+1 ...
  for (int j = 0; j < kNumJoints; ++j) command(j, JointControl::kTorque, 0.0, c + 1);
  command(cm::kActLeftKnee, JointControl::kTorque, 77.0, c + 2);  // overwrites the pending one
  sync(c + 1);
  nodes->poll();
  EXPECT_EQ(nodes->torque_applied()[cm::kActLeftKnee], 0.0);
  auto m = decodeAll(drain());
  EXPECT_TRUE(m.at({MsgKind::kJointState, joint_node(cm::kActLeftKnee)}).joint_state.flags & kJsCmdStale);
  // ... but at c+2.
  for (int j = 0; j < kNumJoints; ++j)
    command(j, JointControl::kTorque, j == cm::kActLeftKnee ? 77.0 : 0.0, c + 2);
  sync(c + 2);
  nodes->poll();
  EXPECT_DOUBLE_EQ(nodes->torque_applied()[cm::kActLeftKnee], 77.0);
  // The clip: 500 N m against the configured 200.
  for (int j = 0; j < kNumJoints; ++j)
    command(j, JointControl::kTorque, j == cm::kActLeftKnee ? 500.0 : 0.0, c + 3);
  sync(c + 3);
  nodes->poll();
  EXPECT_DOUBLE_EQ(nodes->torque_applied()[cm::kActLeftKnee], 200.0);
  m = decodeAll(drain());
  EXPECT_TRUE(m.at({MsgKind::kJointState, joint_node(cm::kActLeftKnee)}).joint_state.flags & kJsSaturated);
}

TEST_F(NodesTest, FootDriveTorqueIsClampedByTheCopLimit) {
  std::uint8_t c = enableAll();
  for (int j = 0; j < kNumJoints; ++j)
    command(j, JointControl::kTorque, j == cm::kActLeftFootPitch ? 120.0 : 0.0, c + 1);
  sync(c + 1);
  nodes->poll();
  drain();
  nodes->advance_period();
  for (int j = 0; j < kNumJoints; ++j)
    command(j, JointControl::kTorque, j == cm::kActLeftFootPitch ? 120.0 : 0.0, c + 2);
  sync(c + 2);
  nodes->poll();
  auto m = decodeAll(drain());
  const double fz = m.at({MsgKind::kFootForce, kFootLeftNode}).foot_force.f_N[2];
  const double reported = m.at({MsgKind::kJointState, joint_node(cm::kActLeftFootPitch)}).joint_state.tau_Nm;
  EXPECT_GT(fz, 100.0);
  EXPECT_NEAR(reported, stride::tables::kFootHalfLength_m * fz, 0.5);  // not the 120 asked for
  EXPECT_NEAR(m.at({MsgKind::kFootMoment, kFootLeftNode}).foot_moment.tau_Nm[1], reported, 0.05);
}

TEST_F(NodesTest, CommandTimeoutGoesToDampingWithEmcy) {
  std::uint8_t c = enableAll();
  sync(c + 1);  // no commands
  nodes->poll();
  EXPECT_EQ(nodes->drive_state(0), DriveState::kTorque);
  drain();
  sync(c + 2);
  nodes->poll();
  EXPECT_EQ(nodes->drive_state(0), DriveState::kDamping);
  auto m = decodeAll(drain());
  EXPECT_EQ(m.at({MsgKind::kEmcy, joint_node(0)}).emcy.code, EmcyCode::kRpdoTimeout);
}

// PROTOCOL.md section 4: no SYNC for 250 ms (the master died) -> damping + EMCY 0x8130.
TEST_F(NodesTest, SyncLossGoesToDampingWithEmcy) {
  enableAll();
  nodes->advance_steps(480);  // 240 ms at 0.5 ms: still within the consumer time
  EXPECT_EQ(nodes->drive_state(0), DriveState::kTorque);
  drain();
  nodes->advance_steps(30);  // 255 ms
  for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(nodes->drive_state(j), DriveState::kDamping) << j;
  auto m = decodeAll(drain());
  EXPECT_EQ(m.at({MsgKind::kEmcy, joint_node(3)}).emcy.code, EmcyCode::kHeartbeatLost);
}

TEST_F(NodesTest, EstopLatchesUntilResetNode) {
  enableAll();
  CanFrame f;
  ASSERT_EQ(encode(Estop{kEstopTest, 0}, f), EncodeError::kOk);
  send(f);
  nodes->poll();
  auto m = decodeAll(drain());
  EXPECT_EQ(m.at({MsgKind::kEmcy, joint_node(3)}).emcy.code, EmcyCode::kEstopReceived);
  EXPECT_EQ(nodes->drive_state(3), DriveState::kEstop);
  EXPECT_EQ(nodes->torque_applied()[3], 0.0);
  nmt(NmtCommand::kResetNode);
  nodes->poll();
  EXPECT_EQ(nodes->drive_state(3), DriveState::kDisabled);
}

TEST_F(NodesTest, HeartbeatEvery100msAndSilentNodeSaysNothing) {
  nmt(NmtCommand::kStart);
  nodes->poll();
  NodeFault nf;
  nf.kind = NodeFault::Kind::kSilent;
  nf.node = kImuNode;
  nf.t_start_s = 0.0;
  nodes->add_fault(nf);
  drain();
  for (int k = 0; k < 40; ++k) nodes->advance_period();  // 0.1 s
  auto frames = drain();
  int hb = 0;
  for (const CanFrame& fr : frames) {
    Message m;
    ASSERT_EQ(decode(fr, m), DecodeError::kOk);
    EXPECT_NE(m.id.node, kImuNode);
    if (m.id.kind == MsgKind::kHeartbeat) {
      ++hb;
      EXPECT_EQ(m.heartbeat.state, NmtState::kOperational);
    }
  }
  EXPECT_EQ(hb, kNumNodes - 1);
}

TEST_F(NodesTest, DriveFaultSendsEmcyAndRecoversOnlyAfterItsWindow) {
  std::uint8_t c = enableAll();
  NodeFault nf;
  nf.kind = NodeFault::Kind::kDriveFault;
  nf.node = joint_node(5);
  nf.t_start_s = 0.0;
  nf.duration_s = 0.01;
  nodes->add_fault(nf);
  nodes->poll();
  auto m = decodeAll(drain());
  EXPECT_EQ(m.at({MsgKind::kEmcy, joint_node(5)}).emcy.code, EmcyCode::kValveFault);
  EXPECT_EQ(nodes->drive_state(5), DriveState::kFault);
  for (int k = 0; k < 8; ++k) nodes->advance_period();  // 20 ms: the window is over
  command(5, JointControl::kDisable, 0.0, c + 1);
  sync(c + 1);
  nodes->poll();
  EXPECT_EQ(nodes->drive_state(5), DriveState::kDisabled);
}

}  // namespace
}  // namespace stride::simhost
