// Codec: round trips, scalings, and rejection (and counting) of malformed frames.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "alloc_guard.h"
#include "stride/drivers/protocol.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;

TEST(Protocol, CobIdsFollowCiA301) {
  EXPECT_EQ(cob_joint_state(1), 0x181u);
  EXPECT_EQ(cob_joint_command(12), 0x20Cu);
  EXPECT_EQ(cob_emcy(kImuNode), 0x0A0u);
  EXPECT_EQ(cob_heartbeat(kFootRightNode), 0x722u);
  EXPECT_EQ(classify(0x080).kind, MsgKind::kSync);
  EXPECT_EQ(classify(0x081).kind, MsgKind::kEmcy);
  EXPECT_EQ(classify(0x1A0).kind, MsgKind::kImuGyro);
  EXPECT_EQ(classify(0x3A0).kind, MsgKind::kImuQuat);
  EXPECT_EQ(classify(0x1A1).kind, MsgKind::kFootForce);
  EXPECT_EQ(classify(0x18D).kind, MsgKind::kUnknown);  // node 13 does not exist
  EXPECT_EQ(classify(0x800).kind, MsgKind::kUnknown);
  for (std::uint8_t n : kAllNodes) EXPECT_GE(node_index(n), 0);
}

TEST(Protocol, JointCommandRoundTrip) {
  JointCommand c;
  c.tau_Nm = -123.46;
  c.q_des_rad = 1.2345;
  c.qd_des_radps = -3.5;
  c.control = JointControl::kTorque;
  c.sync_counter = 17;
  CanFrame f;
  ASSERT_EQ(encode(4, c, f), EncodeError::kOk);
  EXPECT_EQ(f.id, 0x204u);
  EXPECT_EQ(f.len, 8);
  std::uint8_t node = 0;
  JointCommand d;
  ASSERT_EQ(decode(f, node, d), DecodeError::kOk);
  EXPECT_EQ(node, 4);
  EXPECT_NEAR(d.tau_Nm, c.tau_Nm, kScaleTorque_Nm / 2);
  EXPECT_NEAR(d.q_des_rad, c.q_des_rad, kScaleAngle_rad / 2);
  EXPECT_NEAR(d.qd_des_radps, c.qd_des_radps, kScaleJointVel_radps / 2);
  EXPECT_EQ(d.control, JointControl::kTorque);
  EXPECT_EQ(d.sync_counter, 17);
  // Little-endian raw: -123.46 / 0.02 = -6173 = 0xE7E3.
  EXPECT_EQ(f.data[0], 0xE3);
  EXPECT_EQ(f.data[1], 0xE7);
}

TEST(Protocol, EveryMessageRoundTripsThroughGenericDecode) {
  CanFrame f;
  Message m;
  CodecCounters cc;
  JointState s;
  s.q_rad = 0.5;
  s.qd_radps = -1.0;
  s.tau_Nm = 42.0;
  s.state = DriveState::kTorque;
  s.flags = kJsPressureOk | kJsSaturated;
  s.sync_counter = 240;
  ASSERT_EQ(encode(7, s, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_EQ(m.id.kind, MsgKind::kJointState);
  EXPECT_EQ(m.joint_state.state, DriveState::kTorque);
  EXPECT_EQ(m.joint_state.flags, kJsPressureOk | kJsSaturated);
  EXPECT_DOUBLE_EQ(m.joint_state.tau_Nm, 42.0);

  ImuQuat q;
  q.q_WI = {std::cos(0.3), 0.0, std::sin(0.3), 0.0};
  ASSERT_EQ(encode(q, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_NEAR(m.imu_quat.q_WI[2], std::sin(0.3), kScaleQuat);

  FootForce ff;
  ff.f_N = {10.0, -20.0, 780.5};
  ff.sync_counter = 3;
  ASSERT_EQ(encode(kFootLeftNode, ff, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_NEAR(m.foot_force.f_N[2], 780.5, 0.05);

  JointConfig jc;
  jc.tau_max_Nm = 250.0;
  jc.kd_safe_Nmspr = 15.0;
  jc.cmd_timeout_syncs = 3;
  jc.config_id = 0xBEEF;
  ASSERT_EQ(encode(2, jc, true, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_EQ(m.id.kind, MsgKind::kJointConfigAck);
  EXPECT_EQ(m.joint_config.config_id, 0xBEEF);

  Estop e;
  e.reason = kEstopOperator;
  ASSERT_EQ(encode(e, f), EncodeError::kOk);
  EXPECT_EQ(f.id, 0x001u);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);

  Nmt n;
  n.command = NmtCommand::kStart;
  ASSERT_EQ(encode(n, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);

  Emcy em;
  em.code = EmcyCode::kPressureLow;
  em.detail = 0x12345678;
  ASSERT_EQ(encode(3, em, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_EQ(m.emcy.detail, 0x12345678u);

  Sync sy;
  sy.counter = 9;
  ASSERT_EQ(encode(sy, f), EncodeError::kOk);
  ASSERT_EQ(decode(f, m, &cc), DecodeError::kOk);
  EXPECT_EQ(cc.ok(), 8u);
  EXPECT_EQ(cc.rejected(), 0u);
}

TEST(Protocol, MalformedFramesAreRejectedAndCounted) {
  CodecCounters cc;
  Message m;
  JointState s;
  CanFrame good;
  ASSERT_EQ(encode(1, s, good), EncodeError::kOk);

  CanFrame f = good;
  f.len = 7;
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kWrongDlc);
  f = good;
  f.len = 200;  // nonsense length: rejected without reading past the buffer
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kWrongDlc);
  f = good;
  f.id = 0x18F;  // node 15: unknown
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kUnknownId);
  f = good;
  f.flags = kFlagExtended;
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kBadFlags);
  f = good;
  f.data[0] = 0x00;
  f.data[1] = 0x80;  // raw -32768: reserved
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kOutOfRange);
  f = good;
  f.data[6] = 7;  // drive state 7
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kBadEnum);
  f = good;
  f.data[7] = 241;  // SYNC counter beyond 240
  EXPECT_EQ(decode(f, m, &cc), DecodeError::kOutOfRange);

  CanFrame q;
  ImuQuat iq;
  ASSERT_EQ(encode(iq, q), EncodeError::kOk);
  q.data[0] = 0;
  q.data[1] = 0;  // w = 0 -> |q| = 0
  EXPECT_EQ(decode(q, m, &cc), DecodeError::kOutOfRange);

  CanFrame e;
  ASSERT_EQ(encode(Estop{}, e), EncodeError::kOk);
  e.data[1] = 0;
  EXPECT_EQ(decode(e, m, &cc), DecodeError::kBadMagic);

  EXPECT_EQ(cc.ok(), 0u);
  EXPECT_EQ(cc.rejected(), 9u);
  EXPECT_EQ(cc.by_error[static_cast<int>(DecodeError::kWrongDlc)], 2u);

  // Typed decoder given another message: kWrongType.
  std::uint8_t node = 0;
  JointCommand jc;
  EXPECT_EQ(decode(good, node, jc), DecodeError::kWrongType);
}

TEST(Protocol, EncodeRejectsUnrepresentableValues) {
  CanFrame f;
  JointCommand c;
  c.tau_Nm = 700.0;  // > 655.34
  EXPECT_EQ(encode(1, c, f), EncodeError::kOutOfRange);
  c.tau_Nm = std::nan("");
  EXPECT_EQ(encode(1, c, f), EncodeError::kNonFinite);
  c.tau_Nm = 0.0;
  EXPECT_EQ(encode(13, c, f), EncodeError::kBadNode);
  EXPECT_EQ(encode(kFootLeftNode, c, f), EncodeError::kBadNode);
  ImuQuat q;
  q.q_WI = {0.5, 0.0, 0.0, 0.0};
  EXPECT_EQ(encode(q, f), EncodeError::kOutOfRange);
  Sync s;
  s.counter = 0;
  EXPECT_EQ(encode(s, f), EncodeError::kOutOfRange);
}

TEST(Protocol, RandomFramesNeverCrashAndAlwaysCount) {
  std::mt19937_64 rng(12345);
  CodecCounters cc;
  Message m;
  stride::test::AllocGuard guard;
  for (int i = 0; i < 200000; ++i) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(rng() % 0x900);
    f.len = static_cast<std::uint8_t>(rng() % 12);
    f.flags = (rng() % 16 == 0) ? static_cast<std::uint8_t>(rng() & 0x1F) : 0;
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    (void)decode(f, m, &cc);
  }
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(cc.ok() + cc.rejected(), 200000u);
  EXPECT_GT(cc.ok(), 0u);
}

TEST(Protocol, CodecDoesNotAllocate) {
  stride::test::AllocGuard guard;
  CanFrame f;
  Message m;
  for (int i = 0; i < 10000; ++i) {
    JointCommand c;
    c.tau_Nm = i * 0.01;
    (void)encode(1, c, f);
    (void)decode(f, m);
  }
  EXPECT_EQ(guard.allocations(), 0u);
}
