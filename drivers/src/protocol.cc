// The Stride CAN codec. Pure, allocation-free; see protocol.h and PROTOCOL.md.
#include "stride/drivers/protocol.h"

#include <cmath>

namespace stride::drivers::proto {
namespace {

// ---- little-endian field access (bounds are guaranteed by the DLC checks) --
inline void put_u16(CanFrame& f, int at, std::uint16_t v) noexcept {
  f.data[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(v & 0xFF);
  f.data[static_cast<std::size_t>(at + 1)] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_i16(CanFrame& f, int at, std::int16_t v) noexcept {
  put_u16(f, at, static_cast<std::uint16_t>(v));
}
inline void put_u32(CanFrame& f, int at, std::uint32_t v) noexcept {
  put_u16(f, at, static_cast<std::uint16_t>(v & 0xFFFF));
  put_u16(f, at + 2, static_cast<std::uint16_t>(v >> 16));
}
inline std::uint16_t get_u16(const CanFrame& f, int at) noexcept {
  return static_cast<std::uint16_t>(f.data[static_cast<std::size_t>(at)] |
                                    (f.data[static_cast<std::size_t>(at + 1)] << 8));
}
inline std::int16_t get_i16(const CanFrame& f, int at) noexcept {
  return static_cast<std::int16_t>(get_u16(f, at));
}
inline std::uint32_t get_u32(const CanFrame& f, int at) noexcept {
  return static_cast<std::uint32_t>(get_u16(f, at)) | (static_cast<std::uint32_t>(get_u16(f, at + 2)) << 16);
}

/// Physical -> raw int16 with rounding; -32767..32767 only (-32768 is reserved).
inline EncodeError to_i16(double v, double scale, std::int16_t& raw) noexcept {
  if (!std::isfinite(v)) return EncodeError::kNonFinite;
  const double r = std::nearbyint(v / scale);
  if (r < -32767.0 || r > 32767.0) return EncodeError::kOutOfRange;
  raw = static_cast<std::int16_t>(r);
  return EncodeError::kOk;
}
inline EncodeError to_u16(double v, double scale, std::uint16_t& raw) noexcept {
  if (!std::isfinite(v)) return EncodeError::kNonFinite;
  const double r = std::nearbyint(v / scale);
  if (r < 0.0 || r > 65535.0) return EncodeError::kOutOfRange;
  raw = static_cast<std::uint16_t>(r);
  return EncodeError::kOk;
}
/// Raw int16 -> physical; false for the reserved "not available" raw value.
inline bool from_i16(std::int16_t raw, double scale, double& v) noexcept {
  if (raw == kRawNotAvailable) return false;
  v = static_cast<double>(raw) * scale;
  return true;
}

inline void begin(CanFrame& f, std::uint32_t id, std::uint8_t len) noexcept {
  f.id = id;
  f.len = len;
  f.flags = 0;
  f.reserved0 = 0;
  f.reserved1 = 0;
  f.t_rx_ns = 0;
  for (std::size_t i = 0; i < kClassicMaxLen; ++i) f.data[i] = 0;
}

#define STRIDE_TRY_ENC(expr)               \
  do {                                     \
    const EncodeError e_ = (expr);         \
    if (e_ != EncodeError::kOk) return e_; \
  } while (0)

inline bool valid_joint_node(std::uint8_t n) noexcept { return joint_of_node(n) >= 0; }
inline bool valid_foot_node(std::uint8_t n) noexcept { return n == kFootLeftNode || n == kFootRightNode; }
inline bool valid_node(std::uint8_t n) noexcept { return node_index(n) >= 0; }

EncodeError encode3(const std::array<double, 3>& v, double scale, std::uint8_t status, std::uint8_t counter,
                    std::uint32_t id, CanFrame& out) noexcept {
  begin(out, id, 8);
  for (int i = 0; i < 3; ++i) {
    std::int16_t r = 0;
    STRIDE_TRY_ENC(to_i16(v[static_cast<std::size_t>(i)], scale, r));
    put_i16(out, 2 * i, r);
  }
  out.data[6] = status;
  out.data[7] = counter;
  return EncodeError::kOk;
}

DecodeError decode3(const CanFrame& f, double scale, std::array<double, 3>& v, std::uint8_t& status,
                    std::uint8_t& counter) noexcept {
  for (int i = 0; i < 3; ++i)
    if (!from_i16(get_i16(f, 2 * i), scale, v[static_cast<std::size_t>(i)])) return DecodeError::kOutOfRange;
  status = f.data[6];
  counter = f.data[7];
  if (counter > kSyncCounterMax) return DecodeError::kOutOfRange;
  return DecodeError::kOk;
}

/// Common checks: classic 11-bit data frame with the message's DLC.
DecodeError check_frame(const CanFrame& f, MsgKind k) noexcept {
  if (f.flags != 0) return DecodeError::kBadFlags;
  if (f.id > 0x7FF) return DecodeError::kUnknownId;
  if (f.len != dlc_of(k)) return DecodeError::kWrongDlc;
  return DecodeError::kOk;
}

DecodeError expect(const CanFrame& f, MsgKind k, MsgId& id) noexcept {
  if (f.flags != 0) return DecodeError::kBadFlags;
  id = classify(f.id);
  if (id.kind == MsgKind::kUnknown) return DecodeError::kUnknownId;
  if (id.kind != k) return DecodeError::kWrongType;
  return check_frame(f, k);
}

}  // namespace

const char* node_name(std::uint8_t node) noexcept {
  static constexpr const char* kJointNames[kNumJoints] = {
      "L_HIP_X", "L_HIP_Y", "L_HIP_Z",     "L_KNEE",       "R_HIP_X",     "R_HIP_Y",
      "R_HIP_Z", "R_KNEE",  "L_FOOT_ROLL", "L_FOOT_PITCH", "R_FOOT_ROLL", "R_FOOT_PITCH"};
  const int j = joint_of_node(node);
  if (j >= 0) return kJointNames[j];
  if (node == kImuNode) return "IMU";
  if (node == kFootLeftNode) return "L_FOOT_FT";
  if (node == kFootRightNode) return "R_FOOT_FT";
  return "?";
}

const char* to_string(DecodeError e) noexcept {
  switch (e) {
    case DecodeError::kOk:
      return "ok";
    case DecodeError::kUnknownId:
      return "unknown_id";
    case DecodeError::kWrongDlc:
      return "wrong_dlc";
    case DecodeError::kBadFlags:
      return "bad_flags";
    case DecodeError::kOutOfRange:
      return "out_of_range";
    case DecodeError::kBadEnum:
      return "bad_enum";
    case DecodeError::kBadMagic:
      return "bad_magic";
    case DecodeError::kWrongType:
      return "wrong_type";
  }
  return "?";
}

const char* to_string(MsgKind k) noexcept {
  switch (k) {
    case MsgKind::kUnknown:
      return "unknown";
    case MsgKind::kNmt:
      return "NMT";
    case MsgKind::kEstop:
      return "ESTOP";
    case MsgKind::kSync:
      return "SYNC";
    case MsgKind::kEmcy:
      return "EMCY";
    case MsgKind::kJointCommand:
      return "JOINT_CMD";
    case MsgKind::kJointState:
      return "JOINT_STATE";
    case MsgKind::kJointConfig:
      return "JOINT_CONFIG";
    case MsgKind::kJointConfigAck:
      return "JOINT_CONFIG_ACK";
    case MsgKind::kImuGyro:
      return "IMU_GYRO";
    case MsgKind::kImuAccel:
      return "IMU_ACCEL";
    case MsgKind::kImuQuat:
      return "IMU_QUAT";
    case MsgKind::kFootForce:
      return "FOOT_FORCE";
    case MsgKind::kFootMoment:
      return "FOOT_MOMENT";
    case MsgKind::kHeartbeat:
      return "HEARTBEAT";
  }
  return "?";
}

std::uint64_t CodecCounters::rejected() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < by_error.size(); ++i) n += by_error[i];
  return n;
}

MsgId classify(std::uint32_t id) noexcept {
  if (id > 0x7FF) return {};
  if (id == kCobNmt) return {MsgKind::kNmt, 0};
  if (id == kCobEstop) return {MsgKind::kEstop, 0};
  if (id == kCobSync) return {MsgKind::kSync, 0};
  const std::uint32_t fn = id & 0x780;  // CANopen function code
  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  const bool joint = valid_joint_node(node);
  switch (fn) {
    case kCobEmcyBase:
      if (valid_node(node)) return {MsgKind::kEmcy, node};
      break;
    case kCobTpdo1Base:
      if (joint) return {MsgKind::kJointState, node};
      if (node == kImuNode) return {MsgKind::kImuGyro, node};
      if (valid_foot_node(node)) return {MsgKind::kFootForce, node};
      break;
    case kCobRpdo1Base:
      if (joint) return {MsgKind::kJointCommand, node};
      break;
    case kCobTpdo2Base:
      if (joint) return {MsgKind::kJointConfigAck, node};
      if (node == kImuNode) return {MsgKind::kImuAccel, node};
      if (valid_foot_node(node)) return {MsgKind::kFootMoment, node};
      break;
    case kCobRpdo2Base:
      if (joint) return {MsgKind::kJointConfig, node};
      break;
    case kCobTpdo3Base:
      if (node == kImuNode) return {MsgKind::kImuQuat, node};
      break;
    case kCobHeartbeatBase:
      if (valid_node(node)) return {MsgKind::kHeartbeat, node};
      break;
    default:
      break;
  }
  return {};
}

std::uint8_t dlc_of(MsgKind k) noexcept {
  switch (k) {
    case MsgKind::kUnknown:
      return 0;
    case MsgKind::kNmt:
      return 2;
    case MsgKind::kEstop:
      return 4;
    case MsgKind::kSync:
      return 1;
    case MsgKind::kHeartbeat:
      return 1;
    default:
      return 8;
  }
}

// ---- encoders ----------------------------------------------------------------

EncodeError encode(const Sync& m, CanFrame& out) noexcept {
  if (m.counter < 1 || m.counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  begin(out, kCobSync, 1);
  out.data[0] = m.counter;
  return EncodeError::kOk;
}

EncodeError encode(std::uint8_t node, const JointCommand& m, CanFrame& out) noexcept {
  if (!valid_joint_node(node)) return EncodeError::kBadNode;
  if (static_cast<std::uint8_t>(m.control) > kJointControlMax) return EncodeError::kBadEnum;
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  begin(out, cob_joint_command(node), 8);
  std::int16_t r = 0;
  STRIDE_TRY_ENC(to_i16(m.tau_Nm, kScaleTorque_Nm, r));
  put_i16(out, 0, r);
  STRIDE_TRY_ENC(to_i16(m.q_des_rad, kScaleAngle_rad, r));
  put_i16(out, 2, r);
  STRIDE_TRY_ENC(to_i16(m.qd_des_radps, kScaleJointVel_radps, r));
  put_i16(out, 4, r);
  out.data[6] = static_cast<std::uint8_t>(m.control);
  out.data[7] = m.sync_counter;
  return EncodeError::kOk;
}

EncodeError encode(std::uint8_t node, const JointState& m, CanFrame& out) noexcept {
  if (!valid_joint_node(node)) return EncodeError::kBadNode;
  if (static_cast<std::uint8_t>(m.state) > kDriveStateMax) return EncodeError::kBadEnum;
  if ((m.flags & 0x87) != 0) return EncodeError::kBadEnum;  // bits 0..2 are the state, bit 7 reserved
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  begin(out, cob_joint_state(node), 8);
  std::int16_t r = 0;
  STRIDE_TRY_ENC(to_i16(m.q_rad, kScaleAngle_rad, r));
  put_i16(out, 0, r);
  STRIDE_TRY_ENC(to_i16(m.qd_radps, kScaleJointVel_radps, r));
  put_i16(out, 2, r);
  STRIDE_TRY_ENC(to_i16(m.tau_Nm, kScaleTorque_Nm, r));
  put_i16(out, 4, r);
  out.data[6] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(m.state) | m.flags);
  out.data[7] = m.sync_counter;
  return EncodeError::kOk;
}

EncodeError encode(std::uint8_t node, const JointConfig& m, bool ack, CanFrame& out) noexcept {
  if (!valid_joint_node(node)) return EncodeError::kBadNode;
  if (m.cmd_timeout_syncs < 1 || m.cmd_timeout_syncs > 250) return EncodeError::kOutOfRange;
  if (m.flags != 0) return EncodeError::kBadEnum;
  if (!(m.tau_max_Nm > 0.0))
    return std::isfinite(m.tau_max_Nm) ? EncodeError::kOutOfRange : EncodeError::kNonFinite;
  begin(out, ack ? cob_joint_config_ack(node) : cob_joint_config(node), 8);
  std::uint16_t r = 0;
  STRIDE_TRY_ENC(to_u16(m.tau_max_Nm, kScaleConfigTorque_Nm, r));
  if (r == 0) return EncodeError::kOutOfRange;
  put_u16(out, 0, r);
  STRIDE_TRY_ENC(to_u16(m.kd_safe_Nmspr, kScaleConfigDamping_Nmspr, r));
  put_u16(out, 2, r);
  out.data[4] = m.cmd_timeout_syncs;
  out.data[5] = m.flags;
  put_u16(out, 6, m.config_id);
  return EncodeError::kOk;
}

EncodeError encode(const ImuGyro& m, CanFrame& out) noexcept {
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  return encode3(m.w_I_radps, kScaleGyro_radps, m.status, m.sync_counter, cob_imu_gyro(), out);
}
EncodeError encode(const ImuAccel& m, CanFrame& out) noexcept {
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  return encode3(m.f_I_mps2, kScaleAccel_mps2, m.status, m.sync_counter, cob_imu_accel(), out);
}
EncodeError encode(const ImuQuat& m, CanFrame& out) noexcept {
  double n2 = 0.0;
  for (double c : m.q_WI) n2 += c * c;
  if (!std::isfinite(n2)) return EncodeError::kNonFinite;
  if (std::fabs(std::sqrt(n2) - 1.0) > kQuatNormTolerance) return EncodeError::kOutOfRange;
  begin(out, cob_imu_quat(), 8);
  for (int i = 0; i < 4; ++i) {
    std::int16_t r = 0;
    STRIDE_TRY_ENC(to_i16(m.q_WI[static_cast<std::size_t>(i)], kScaleQuat, r));
    put_i16(out, 2 * i, r);
  }
  return EncodeError::kOk;
}
EncodeError encode(std::uint8_t node, const FootForce& m, CanFrame& out) noexcept {
  if (!valid_foot_node(node)) return EncodeError::kBadNode;
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  return encode3(m.f_N, kScaleForce_N, m.status, m.sync_counter, cob_foot_force(node), out);
}
EncodeError encode(std::uint8_t node, const FootMoment& m, CanFrame& out) noexcept {
  if (!valid_foot_node(node)) return EncodeError::kBadNode;
  if (m.sync_counter > kSyncCounterMax) return EncodeError::kOutOfRange;
  return encode3(m.tau_Nm, kScaleMoment_Nm, m.status, m.sync_counter, cob_foot_moment(node), out);
}

namespace {
bool valid_nmt_state(std::uint8_t s) noexcept { return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F; }
bool valid_nmt_command(std::uint8_t c) noexcept {
  return c == 0x01 || c == 0x02 || c == 0x80 || c == 0x81 || c == 0x82;
}
}  // namespace

EncodeError encode(std::uint8_t node, const Heartbeat& m, CanFrame& out) noexcept {
  if (!valid_node(node)) return EncodeError::kBadNode;
  if (!valid_nmt_state(static_cast<std::uint8_t>(m.state))) return EncodeError::kBadEnum;
  begin(out, cob_heartbeat(node), 1);
  out.data[0] = static_cast<std::uint8_t>(m.state);
  return EncodeError::kOk;
}
EncodeError encode(const Nmt& m, CanFrame& out) noexcept {
  if (!valid_nmt_command(static_cast<std::uint8_t>(m.command))) return EncodeError::kBadEnum;
  if (m.node != 0 && !valid_node(m.node)) return EncodeError::kBadNode;
  begin(out, kCobNmt, 2);
  out.data[0] = static_cast<std::uint8_t>(m.command);
  out.data[1] = m.node;
  return EncodeError::kOk;
}
EncodeError encode(std::uint8_t node, const Emcy& m, CanFrame& out) noexcept {
  if (!valid_node(node)) return EncodeError::kBadNode;
  begin(out, cob_emcy(node), 8);
  put_u16(out, 0, static_cast<std::uint16_t>(m.code));
  out.data[2] = m.error_register;
  out.data[3] = m.state;
  put_u32(out, 4, m.detail);
  return EncodeError::kOk;
}
EncodeError encode(const Estop& m, CanFrame& out) noexcept {
  if (m.source != 0 && !valid_node(m.source)) return EncodeError::kBadNode;
  begin(out, kCobEstop, 4);
  out.data[0] = kEstopMagic0;
  out.data[1] = kEstopMagic1;
  out.data[2] = m.reason;
  out.data[3] = m.source;
  return EncodeError::kOk;
}

// ---- typed decoders ------------------------------------------------------------

DecodeError decode(const CanFrame& f, Sync& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kSync, id); e != DecodeError::kOk) return e;
  if (f.data[0] < 1 || f.data[0] > kSyncCounterMax) return DecodeError::kOutOfRange;
  out.counter = f.data[0];
  return DecodeError::kOk;
}

DecodeError decode(const CanFrame& f, std::uint8_t& node, JointCommand& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kJointCommand, id); e != DecodeError::kOk) return e;
  if (f.data[6] > kJointControlMax) return DecodeError::kBadEnum;
  if (f.data[7] > kSyncCounterMax) return DecodeError::kOutOfRange;
  if (!from_i16(get_i16(f, 0), kScaleTorque_Nm, out.tau_Nm) ||
      !from_i16(get_i16(f, 2), kScaleAngle_rad, out.q_des_rad) ||
      !from_i16(get_i16(f, 4), kScaleJointVel_radps, out.qd_des_radps))
    return DecodeError::kOutOfRange;
  out.control = static_cast<JointControl>(f.data[6]);
  out.sync_counter = f.data[7];
  node = id.node;
  return DecodeError::kOk;
}

DecodeError decode(const CanFrame& f, std::uint8_t& node, JointState& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kJointState, id); e != DecodeError::kOk) return e;
  const std::uint8_t b6 = f.data[6];
  if ((b6 & 0x07) > kDriveStateMax || (b6 & kJsReserved7) != 0) return DecodeError::kBadEnum;
  if (f.data[7] > kSyncCounterMax) return DecodeError::kOutOfRange;
  if (!from_i16(get_i16(f, 0), kScaleAngle_rad, out.q_rad) ||
      !from_i16(get_i16(f, 2), kScaleJointVel_radps, out.qd_radps) ||
      !from_i16(get_i16(f, 4), kScaleTorque_Nm, out.tau_Nm))
    return DecodeError::kOutOfRange;
  out.state = static_cast<DriveState>(b6 & 0x07);
  out.flags = static_cast<std::uint8_t>(b6 & 0x78);
  out.sync_counter = f.data[7];
  node = id.node;
  return DecodeError::kOk;
}

DecodeError decode(const CanFrame& f, std::uint8_t& node, JointConfig& out, bool& ack) noexcept {
  if (f.flags != 0) return DecodeError::kBadFlags;
  const MsgId id = classify(f.id);
  if (id.kind == MsgKind::kUnknown) return DecodeError::kUnknownId;
  if (id.kind != MsgKind::kJointConfig && id.kind != MsgKind::kJointConfigAck) return DecodeError::kWrongType;
  if (const DecodeError e = check_frame(f, id.kind); e != DecodeError::kOk) return e;
  const std::uint16_t tau = get_u16(f, 0);
  if (tau == 0) return DecodeError::kOutOfRange;
  if (f.data[4] < 1 || f.data[4] > 250) return DecodeError::kOutOfRange;
  if (f.data[5] != 0) return DecodeError::kBadEnum;
  out.tau_max_Nm = tau * kScaleConfigTorque_Nm;
  out.kd_safe_Nmspr = get_u16(f, 2) * kScaleConfigDamping_Nmspr;
  out.cmd_timeout_syncs = f.data[4];
  out.flags = f.data[5];
  out.config_id = get_u16(f, 6);
  ack = id.kind == MsgKind::kJointConfigAck;
  node = id.node;
  return DecodeError::kOk;
}

DecodeError decode(const CanFrame& f, ImuGyro& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kImuGyro, id); e != DecodeError::kOk) return e;
  return decode3(f, kScaleGyro_radps, out.w_I_radps, out.status, out.sync_counter);
}
DecodeError decode(const CanFrame& f, ImuAccel& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kImuAccel, id); e != DecodeError::kOk) return e;
  return decode3(f, kScaleAccel_mps2, out.f_I_mps2, out.status, out.sync_counter);
}
DecodeError decode(const CanFrame& f, ImuQuat& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kImuQuat, id); e != DecodeError::kOk) return e;
  double n2 = 0.0;
  for (int i = 0; i < 4; ++i) {
    double& c = out.q_WI[static_cast<std::size_t>(i)];
    if (!from_i16(get_i16(f, 2 * i), kScaleQuat, c)) return DecodeError::kOutOfRange;
    n2 += c * c;
  }
  if (std::fabs(std::sqrt(n2) - 1.0) > kQuatNormTolerance) return DecodeError::kOutOfRange;
  return DecodeError::kOk;
}
DecodeError decode(const CanFrame& f, std::uint8_t& node, FootForce& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kFootForce, id); e != DecodeError::kOk) return e;
  node = id.node;
  return decode3(f, kScaleForce_N, out.f_N, out.status, out.sync_counter);
}
DecodeError decode(const CanFrame& f, std::uint8_t& node, FootMoment& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kFootMoment, id); e != DecodeError::kOk) return e;
  node = id.node;
  return decode3(f, kScaleMoment_Nm, out.tau_Nm, out.status, out.sync_counter);
}
DecodeError decode(const CanFrame& f, std::uint8_t& node, Heartbeat& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kHeartbeat, id); e != DecodeError::kOk) return e;
  if (!valid_nmt_state(f.data[0])) return DecodeError::kBadEnum;
  out.state = static_cast<NmtState>(f.data[0]);
  node = id.node;
  return DecodeError::kOk;
}
DecodeError decode(const CanFrame& f, Nmt& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kNmt, id); e != DecodeError::kOk) return e;
  if (!valid_nmt_command(f.data[0])) return DecodeError::kBadEnum;
  if (f.data[1] != 0 && !valid_node(f.data[1])) return DecodeError::kOutOfRange;
  out.command = static_cast<NmtCommand>(f.data[0]);
  out.node = f.data[1];
  return DecodeError::kOk;
}
DecodeError decode(const CanFrame& f, std::uint8_t& node, Emcy& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kEmcy, id); e != DecodeError::kOk) return e;
  out.code = static_cast<EmcyCode>(get_u16(f, 0));
  out.error_register = f.data[2];
  out.state = f.data[3];
  out.detail = get_u32(f, 4);
  node = id.node;
  return DecodeError::kOk;
}
DecodeError decode(const CanFrame& f, Estop& out) noexcept {
  MsgId id;
  if (const DecodeError e = expect(f, MsgKind::kEstop, id); e != DecodeError::kOk) return e;
  if (f.data[0] != kEstopMagic0 || f.data[1] != kEstopMagic1) return DecodeError::kBadMagic;
  if (f.data[3] != 0 && !valid_node(f.data[3])) return DecodeError::kOutOfRange;
  out.reason = f.data[2];
  out.source = f.data[3];
  return DecodeError::kOk;
}

// ---- generic decoder -----------------------------------------------------------

DecodeError decode(const CanFrame& f, Message& out, CodecCounters* counters) noexcept {
  DecodeError e = DecodeError::kOk;
  if (f.flags != 0) {
    e = DecodeError::kBadFlags;
  } else {
    out.id = classify(f.id);
    std::uint8_t node = 0;
    bool ack = false;
    switch (out.id.kind) {
      case MsgKind::kUnknown:
        e = DecodeError::kUnknownId;
        break;
      case MsgKind::kNmt:
        e = decode(f, out.nmt);
        break;
      case MsgKind::kEstop:
        e = decode(f, out.estop);
        break;
      case MsgKind::kSync:
        e = decode(f, out.sync);
        break;
      case MsgKind::kEmcy:
        e = decode(f, node, out.emcy);
        break;
      case MsgKind::kJointCommand:
        e = decode(f, node, out.joint_command);
        break;
      case MsgKind::kJointState:
        e = decode(f, node, out.joint_state);
        break;
      case MsgKind::kJointConfig:
      case MsgKind::kJointConfigAck:
        e = decode(f, node, out.joint_config, ack);
        break;
      case MsgKind::kImuGyro:
        e = decode(f, out.imu_gyro);
        break;
      case MsgKind::kImuAccel:
        e = decode(f, out.imu_accel);
        break;
      case MsgKind::kImuQuat:
        e = decode(f, out.imu_quat);
        break;
      case MsgKind::kFootForce:
        e = decode(f, node, out.foot_force);
        break;
      case MsgKind::kFootMoment:
        e = decode(f, node, out.foot_moment);
        break;
      case MsgKind::kHeartbeat:
        e = decode(f, node, out.heartbeat);
        break;
    }
  }
  if (counters != nullptr) counters->count(e);
  return e;
}

}  // namespace stride::drivers::proto
