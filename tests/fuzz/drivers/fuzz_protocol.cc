// libFuzzer: the Stride codec on arbitrary frames. Properties: decode never
// crashes or reads past frame.len (ASan/UBSan), every outcome is counted, and a
// frame that decodes re-encodes to the same bytes (decode is exact on valid
// frames) and decodes again to the same kind.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "stride/drivers/protocol.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;

namespace {
bool reencode(const Message& m, CanFrame& g) {
  const std::uint8_t node = m.id.node;
  EncodeError e = EncodeError::kBadEnum;
  switch (m.id.kind) {
    case MsgKind::kNmt:
      e = encode(m.nmt, g);
      break;
    case MsgKind::kEstop:
      e = encode(m.estop, g);
      break;
    case MsgKind::kSync:
      e = encode(m.sync, g);
      break;
    case MsgKind::kEmcy:
      e = encode(node, m.emcy, g);
      break;
    case MsgKind::kJointCommand:
      e = encode(node, m.joint_command, g);
      break;
    case MsgKind::kJointState:
      e = encode(node, m.joint_state, g);
      break;
    case MsgKind::kJointConfig:
      e = encode(node, m.joint_config, false, g);
      break;
    case MsgKind::kJointConfigAck:
      e = encode(node, m.joint_config, true, g);
      break;
    case MsgKind::kImuGyro:
      e = encode(m.imu_gyro, g);
      break;
    case MsgKind::kImuAccel:
      e = encode(m.imu_accel, g);
      break;
    case MsgKind::kImuQuat:
      e = encode(m.imu_quat, g);
      break;
    case MsgKind::kFootForce:
      e = encode(node, m.foot_force, g);
      break;
    case MsgKind::kFootMoment:
      e = encode(node, m.foot_moment, g);
      break;
    case MsgKind::kHeartbeat:
      e = encode(node, m.heartbeat, g);
      break;
    case MsgKind::kUnknown:
      break;
  }
  return e == EncodeError::kOk;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CodecCounters cc;
  std::size_t n = 0;
  // Each frame: id (2 bytes LE), len (1), flags (1), then len payload bytes (as many as remain).
  while (size >= 4) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(data[0] | (data[1] << 8)) & 0x0FFF;
    f.len = data[2];
    f.flags = data[3];
    data += 4;
    size -= 4;
    const std::size_t take = size < kFdMaxLen ? size : kFdMaxLen;
    const std::size_t want = f.len < take ? f.len : take;
    std::memcpy(f.data.data(), data, want);
    data += want;
    size -= want;
    ++n;
    Message m;
    if (decode(f, m, &cc) != DecodeError::kOk) continue;
    CanFrame g;
    if (!reencode(m, g)) std::abort();    // a decoded message must be encodable
    if (!same_frame(f, g)) std::abort();  // ... to the very same bytes
    Message m2;
    if (decode(g, m2) != DecodeError::kOk || m2.id.kind != m.id.kind) std::abort();
  }
  if (cc.ok() + cc.rejected() != n) std::abort();
  return 0;
}
