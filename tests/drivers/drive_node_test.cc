// The node-side protocol state machine (drive_node.h): every drive transition, its
// EMCYs, the command latch and timeout, and the NMT states.
#include "stride/drivers/drive_node.h"

#include <gtest/gtest.h>

using namespace stride::drivers;
using namespace stride::drivers::proto;

namespace {

JointConfig config(std::uint8_t timeout_syncs = 3) {
  JointConfig c;
  c.tau_max_Nm = 100.0;
  c.kd_safe_Nmspr = 8.0;
  c.cmd_timeout_syncs = timeout_syncs;
  return c;
}

JointCommand command(JointControl control, std::uint8_t sync, double tau_Nm = 0.0) {
  JointCommand c;
  c.control = control;
  c.sync_counter = sync;
  c.tau_Nm = tau_Nm;
  return c;
}

// A configured drive taken through the handshake to kTorque at SYNC 2.
DriveNode torque_drive(std::uint8_t timeout_syncs = 3) {
  DriveNode d;
  d.on_config(config(timeout_syncs));
  d.on_command(command(JointControl::kEnableRequest, 1));
  EXPECT_FALSE(d.on_sync(1, true).send);
  EXPECT_EQ(d.state(), DriveState::kEnabled);
  d.on_command(command(JointControl::kTorque, 2, 12.5));
  EXPECT_FALSE(d.on_sync(2, true).send);
  EXPECT_EQ(d.state(), DriveState::kTorque);
  return d;
}

TEST(DriveNode, NmtStates) {
  EXPECT_EQ(nmt_after(NmtCommand::kStart), NmtState::kOperational);
  EXPECT_EQ(nmt_after(NmtCommand::kStop), NmtState::kStopped);
  EXPECT_EQ(nmt_after(NmtCommand::kEnterPreOperational), NmtState::kPreOperational);
  EXPECT_EQ(nmt_after(NmtCommand::kResetNode), NmtState::kPreOperational);
  EXPECT_EQ(nmt_after(NmtCommand::kResetCommunication), NmtState::kPreOperational);
  EXPECT_TRUE(nmt_is_reset(NmtCommand::kResetNode));
  EXPECT_TRUE(nmt_is_reset(NmtCommand::kResetCommunication));
  EXPECT_FALSE(nmt_is_reset(NmtCommand::kStart));
}

TEST(DriveNode, HandshakeThenTorque) {
  DriveNode d = torque_drive();
  EXPECT_DOUBLE_EQ(d.torque_demand_Nm(3.0), 12.5);
  EXPECT_FALSE(d.cmd_stale());
  EXPECT_EQ(d.latched().tau_Nm, 12.5);
}

TEST(DriveNode, EnableRefusedWhenNotConfigured) {
  DriveNode d;
  d.on_command(command(JointControl::kEnableRequest, 1));
  const DriveEmcy e = d.on_sync(1, true);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kEnableRefused);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
}

TEST(DriveNode, TorqueWithoutEnableIsRejectedOnce) {
  DriveNode d;
  d.on_config(config());
  d.on_command(command(JointControl::kTorque, 1, 5.0));
  const DriveEmcy e = d.on_sync(1, true);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kCommandRejected);
  d.on_command(command(JointControl::kTorque, 2, 5.0));
  EXPECT_FALSE(d.on_sync(2, true).send);  // reported once
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  EXPECT_EQ(d.torque_demand_Nm(1.0), 0.0);
}

TEST(DriveNode, CommandForAnotherSyncIsNotLatched) {
  DriveNode d = torque_drive();
  d.on_command(command(JointControl::kTorque, 4, 50.0));  // meant for SYNC 4
  EXPECT_FALSE(d.on_sync(3, true).send);
  EXPECT_TRUE(d.cmd_stale());
  EXPECT_DOUBLE_EQ(d.torque_demand_Nm(0.0), 12.5);  // the last one is held
}

TEST(DriveNode, CommandTimeoutDamps) {
  DriveNode d = torque_drive(3);
  EXPECT_FALSE(d.on_sync(3, true).send);
  EXPECT_FALSE(d.on_sync(4, true).send);
  const DriveEmcy e = d.on_sync(5, true);  // third stale SYNC
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kRpdoTimeout);
  EXPECT_EQ(e.detail, 3u);
  EXPECT_EQ(d.state(), DriveState::kDamping);
  EXPECT_DOUBLE_EQ(d.torque_demand_Nm(2.0), -16.0);
  d.on_command(command(JointControl::kTorque, 6, 1.0));  // a fresh torque command resumes
  EXPECT_FALSE(d.on_sync(6, true).send);
  EXPECT_EQ(d.state(), DriveState::kTorque);
}

TEST(DriveNode, DefaultsDoNotConfigureAndAZeroTimeoutIsOneSync) {
  DriveNode d(config());
  d.on_command(command(JointControl::kEnableRequest, 1));
  (void)d.on_sync(1, true);
  EXPECT_EQ(d.state(), DriveState::kDisabled);  // defaults do not make it configured
  DriveNode c = torque_drive(0);                // timeout 0 counts as 1
  EXPECT_TRUE(c.on_sync(3, true).send);
  EXPECT_EQ(c.state(), DriveState::kDamping);
}

TEST(DriveNode, NotOperationalLatchesNothing) {
  DriveNode d;
  d.on_config(config());
  d.on_command(command(JointControl::kEnableRequest, 1));
  (void)d.on_sync(1, false);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  EXPECT_TRUE(d.cmd_stale());
}

TEST(DriveNode, NmtStopDisablesAndDropsThePendingCommand) {
  DriveNode d = torque_drive();
  d.on_command(command(JointControl::kTorque, 3, 1.0));
  d.on_nmt(NmtCommand::kStop, NmtState::kStopped);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  d.on_nmt(NmtCommand::kStart, NmtState::kOperational);
  (void)d.on_sync(3, true);
  EXPECT_TRUE(d.cmd_stale());
  EXPECT_TRUE(d.configured());  // the configuration survives stop/start
}

TEST(DriveNode, DampingRequest) {
  DriveNode d = torque_drive();
  d.on_command(command(JointControl::kDamping, 3));
  (void)d.on_sync(3, true);
  EXPECT_EQ(d.state(), DriveState::kDamping);
  d.on_command(command(JointControl::kDisable, 4));
  (void)d.on_sync(4, true);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  d.on_command(command(JointControl::kDamping, 5));
  (void)d.on_sync(5, true);
  EXPECT_EQ(d.state(), DriveState::kDisabled);  // a disabled drive stays disabled
}

TEST(DriveNode, EstopLatchesUntilResetNode) {
  DriveNode d = torque_drive();
  DriveEmcy e = d.on_estop(7);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kEstopReceived);
  EXPECT_EQ(e.detail, 7u);
  EXPECT_FALSE(d.on_estop(7).send);  // already latched
  EXPECT_EQ(d.torque_demand_Nm(1.0), 0.0);
  d.on_command(command(JointControl::kDisable, 3));
  (void)d.on_sync(3, true);
  EXPECT_EQ(d.state(), DriveState::kEstop);
  d.on_nmt(NmtCommand::kResetCommunication, NmtState::kPreOperational);
  EXPECT_EQ(d.state(), DriveState::kEstop);
  d.on_nmt(NmtCommand::kResetNode, NmtState::kPreOperational);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  EXPECT_FALSE(d.configured());  // reset node restores the defaults
}

TEST(DriveNode, FaultNeedsTheWindowClosedAndADisable) {
  DriveNode d = torque_drive();
  DriveEmcy e = d.set_fault(true, 4);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kValveFault);
  EXPECT_EQ(e.detail, 4u);
  EXPECT_FALSE(d.set_fault(true, 4).send);
  d.on_command(command(JointControl::kDisable, 3));
  EXPECT_FALSE(d.on_sync(3, true).send);
  EXPECT_EQ(d.state(), DriveState::kFault);  // window still open
  EXPECT_FALSE(d.set_fault(false, 4).send);
  d.on_command(command(JointControl::kDamping, 4));
  (void)d.on_sync(4, true);
  EXPECT_EQ(d.state(), DriveState::kFault);  // only a disable resets it
  d.on_command(command(JointControl::kDisable, 5));
  e = d.on_sync(5, true);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kNoError);
  EXPECT_EQ(d.state(), DriveState::kDisabled);
}

TEST(DriveNode, FaultDoesNotOverrideEstop) {
  DriveNode d = torque_drive();
  (void)d.on_estop(1);
  EXPECT_FALSE(d.set_fault(true, 0).send);
  EXPECT_EQ(d.state(), DriveState::kEstop);
}

TEST(DriveNode, SyncLossDampsATorqueDrive) {
  DriveNode d = torque_drive();
  const DriveEmcy e = d.on_sync_lost(2);
  EXPECT_TRUE(e.send);
  EXPECT_EQ(e.code, EmcyCode::kHeartbeatLost);
  EXPECT_EQ(d.state(), DriveState::kDamping);
  EXPECT_FALSE(d.on_sync_lost(2).send);
}

}  // namespace
