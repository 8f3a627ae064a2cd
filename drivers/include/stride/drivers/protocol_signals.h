#pragma once
/// @file
/// The Stride protocol as data: every message's COB-ID, DLC, sender and signal
/// layout (start bit, length, sign, scale, range, unit), using the same scale
/// constants as the codec (protocol.h). The DBC file drivers/stride.dbc is
/// generated from this table by `stride-dbc` (tools/busload), and a test checks
/// that the DBC and the codec agree bit for bit on every message.
/// RT-safe: constexpr data.

#include <cstdint>
#include <span>
#include <string>

#include "stride/drivers/protocol.h"

namespace stride::drivers::proto {

/// One signal, Intel (little-endian) byte order, DBC bit numbering (start = LSB).
struct SignalDef {
  const char* name;
  std::uint16_t start_bit;
  std::uint8_t bits;
  bool is_signed;
  double scale;
  double min;
  double max;
  const char* unit;
};

/// Which nodes a message exists for (one DBC message per node).
enum class NodeClass : std::uint8_t { kNone, kJoints, kImu, kFeet, kAll };

struct MessageDef {
  const char* name;  ///< DBC message name prefix (node name appended when per node)
  MsgKind kind;
  std::uint32_t cob_base;  ///< COB-ID (+ node id when nodes != kNone)
  NodeClass nodes;
  std::uint8_t dlc;
  bool from_master;  ///< sender: the master (else the node itself)
  const SignalDef* signals;
  std::uint8_t num_signals;
  const char* comment;
};

namespace sig {
inline constexpr double kI16 = 32767.0;
inline constexpr SignalDef kSync[] = {{"counter", 0, 8, false, 1.0, 1, kSyncCounterMax, ""}};
inline constexpr SignalDef kNmt[] = {{"command", 0, 8, false, 1.0, 0, 255, ""},
                                     {"node", 8, 8, false, 1.0, 0, 127, ""}};
inline constexpr SignalDef kEstop[] = {{"magic0", 0, 8, false, 1.0, 0, 255, ""},
                                       {"magic1", 8, 8, false, 1.0, 0, 255, ""},
                                       {"reason", 16, 8, false, 1.0, 0, 255, ""},
                                       {"source", 24, 8, false, 1.0, 0, 127, ""}};
inline constexpr SignalDef kJointCmd[] = {
    {"tau_Nm", 0, 16, true, kScaleTorque_Nm, -kI16* kScaleTorque_Nm, kI16* kScaleTorque_Nm, "Nm"},
    {"q_des_rad", 16, 16, true, kScaleAngle_rad, -kI16* kScaleAngle_rad, kI16* kScaleAngle_rad, "rad"},
    {"qd_des_radps", 32, 16, true, kScaleJointVel_radps, -kI16* kScaleJointVel_radps,
     kI16* kScaleJointVel_radps, "rad/s"},
    {"control", 48, 8, false, 1.0, 0, kJointControlMax, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kJointState[] = {
    {"q_rad", 0, 16, true, kScaleAngle_rad, -kI16* kScaleAngle_rad, kI16* kScaleAngle_rad, "rad"},
    {"qd_radps", 16, 16, true, kScaleJointVel_radps, -kI16* kScaleJointVel_radps, kI16* kScaleJointVel_radps,
     "rad/s"},
    {"tau_Nm", 32, 16, true, kScaleTorque_Nm, -kI16* kScaleTorque_Nm, kI16* kScaleTorque_Nm, "Nm"},
    {"drive_state", 48, 3, false, 1.0, 0, kDriveStateMax, ""},
    {"pressure_ok", 51, 1, false, 1.0, 0, 1, ""},
    {"saturated", 52, 1, false, 1.0, 0, 1, ""},
    {"cmd_stale", 53, 1, false, 1.0, 0, 1, ""},
    {"at_limit", 54, 1, false, 1.0, 0, 1, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kJointConfig[] = {{"tau_max_Nm", 0, 16, false, kScaleConfigTorque_Nm,
                                              kScaleConfigTorque_Nm, 65535 * kScaleConfigTorque_Nm, "Nm"},
                                             {"kd_safe_Nmspr", 16, 16, false, kScaleConfigDamping_Nmspr, 0,
                                              65535 * kScaleConfigDamping_Nmspr, "Nm.s/rad"},
                                             {"cmd_timeout_syncs", 32, 8, false, 1.0, 1, 250, ""},
                                             {"flags", 40, 8, false, 1.0, 0, 0, ""},
                                             {"config_id", 48, 16, false, 1.0, 0, 65535, ""}};
inline constexpr SignalDef kImuGyro[] = {
    {"w_x_radps", 0, 16, true, kScaleGyro_radps, -kI16* kScaleGyro_radps, kI16* kScaleGyro_radps, "rad/s"},
    {"w_y_radps", 16, 16, true, kScaleGyro_radps, -kI16* kScaleGyro_radps, kI16* kScaleGyro_radps, "rad/s"},
    {"w_z_radps", 32, 16, true, kScaleGyro_radps, -kI16* kScaleGyro_radps, kI16* kScaleGyro_radps, "rad/s"},
    {"status", 48, 8, false, 1.0, 0, 255, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kImuAccel[] = {
    {"f_x_mps2", 0, 16, true, kScaleAccel_mps2, -kI16* kScaleAccel_mps2, kI16* kScaleAccel_mps2, "m/s^2"},
    {"f_y_mps2", 16, 16, true, kScaleAccel_mps2, -kI16* kScaleAccel_mps2, kI16* kScaleAccel_mps2, "m/s^2"},
    {"f_z_mps2", 32, 16, true, kScaleAccel_mps2, -kI16* kScaleAccel_mps2, kI16* kScaleAccel_mps2, "m/s^2"},
    {"status", 48, 8, false, 1.0, 0, 255, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kImuQuat[] = {
    {"q_w", 0, 16, true, kScaleQuat, -kI16* kScaleQuat, kI16* kScaleQuat, ""},
    {"q_x", 16, 16, true, kScaleQuat, -kI16* kScaleQuat, kI16* kScaleQuat, ""},
    {"q_y", 32, 16, true, kScaleQuat, -kI16* kScaleQuat, kI16* kScaleQuat, ""},
    {"q_z", 48, 16, true, kScaleQuat, -kI16* kScaleQuat, kI16* kScaleQuat, ""}};
inline constexpr SignalDef kFootForce[] = {
    {"f_x_N", 0, 16, true, kScaleForce_N, -kI16* kScaleForce_N, kI16* kScaleForce_N, "N"},
    {"f_y_N", 16, 16, true, kScaleForce_N, -kI16* kScaleForce_N, kI16* kScaleForce_N, "N"},
    {"f_z_N", 32, 16, true, kScaleForce_N, -kI16* kScaleForce_N, kI16* kScaleForce_N, "N"},
    {"status", 48, 8, false, 1.0, 0, 255, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kFootMoment[] = {
    {"tau_x_Nm", 0, 16, true, kScaleMoment_Nm, -kI16* kScaleMoment_Nm, kI16* kScaleMoment_Nm, "Nm"},
    {"tau_y_Nm", 16, 16, true, kScaleMoment_Nm, -kI16* kScaleMoment_Nm, kI16* kScaleMoment_Nm, "Nm"},
    {"tau_z_Nm", 32, 16, true, kScaleMoment_Nm, -kI16* kScaleMoment_Nm, kI16* kScaleMoment_Nm, "Nm"},
    {"status", 48, 8, false, 1.0, 0, 255, ""},
    {"sync_counter", 56, 8, false, 1.0, 0, kSyncCounterMax, ""}};
inline constexpr SignalDef kEmcy[] = {{"error_code", 0, 16, false, 1.0, 0, 65535, ""},
                                      {"error_register", 16, 8, false, 1.0, 0, 255, ""},
                                      {"state", 24, 8, false, 1.0, 0, 255, ""},
                                      {"detail", 32, 32, false, 1.0, 0, 4294967295.0, ""}};
inline constexpr SignalDef kHeartbeat[] = {{"nmt_state", 0, 8, false, 1.0, 0, 127, ""}};
}  // namespace sig

#define STRIDE_SIGS(a) a, static_cast<std::uint8_t>(sizeof(a) / sizeof(a[0]))
inline constexpr MessageDef kMessages[] = {
    {"NMT", MsgKind::kNmt, kCobNmt, NodeClass::kNone, 2, true, STRIDE_SIGS(sig::kNmt),
     "CiA 301 NMT node control"},
    {"ESTOP", MsgKind::kEstop, kCobEstop, NodeClass::kNone, 4, true, STRIDE_SIGS(sig::kEstop),
     "Emergency stop: magic 0xE5 0x1A; every node drops torque and latches"},
    {"SYNC", MsgKind::kSync, kCobSync, NodeClass::kNone, 1, true, STRIDE_SIGS(sig::kSync),
     "CiA 301 SYNC with counter"},
    {"EMCY", MsgKind::kEmcy, kCobEmcyBase, NodeClass::kAll, 8, false, STRIDE_SIGS(sig::kEmcy),
     "CiA 301 emergency"},
    {"JOINT_STATE", MsgKind::kJointState, kCobTpdo1Base, NodeClass::kJoints, 8, false,
     STRIDE_SIGS(sig::kJointState), "TPDO1: joint state sampled at SYNC"},
    {"JOINT_CMD", MsgKind::kJointCommand, kCobRpdo1Base, NodeClass::kJoints, 8, true,
     STRIDE_SIGS(sig::kJointCmd), "RPDO1: joint command, effective at the next SYNC"},
    {"JOINT_CONFIG_ACK", MsgKind::kJointConfigAck, kCobTpdo2Base, NodeClass::kJoints, 8, false,
     STRIDE_SIGS(sig::kJointConfig), "TPDO2: echo of the applied configuration"},
    {"JOINT_CONFIG", MsgKind::kJointConfig, kCobRpdo2Base, NodeClass::kJoints, 8, true,
     STRIDE_SIGS(sig::kJointConfig), "RPDO2: joint configuration (pre-operational)"},
    {"IMU_GYRO", MsgKind::kImuGyro, kCobTpdo1Base, NodeClass::kImu, 8, false, STRIDE_SIGS(sig::kImuGyro),
     "TPDO1: angular rate, IMU frame"},
    {"IMU_ACCEL", MsgKind::kImuAccel, kCobTpdo2Base, NodeClass::kImu, 8, false, STRIDE_SIGS(sig::kImuAccel),
     "TPDO2: specific force, IMU frame"},
    {"IMU_QUAT", MsgKind::kImuQuat, kCobTpdo3Base, NodeClass::kImu, 8, false, STRIDE_SIGS(sig::kImuQuat),
     "TPDO3: orientation q_WI (w, x, y, z)"},
    {"FOOT_FORCE", MsgKind::kFootForce, kCobTpdo1Base, NodeClass::kFeet, 8, false,
     STRIDE_SIGS(sig::kFootForce), "TPDO1: ground force on the foot, sensor frame"},
    {"FOOT_MOMENT", MsgKind::kFootMoment, kCobTpdo2Base, NodeClass::kFeet, 8, false,
     STRIDE_SIGS(sig::kFootMoment), "TPDO2: moment about the sensor origin, sensor frame"},
    {"HEARTBEAT", MsgKind::kHeartbeat, kCobHeartbeatBase, NodeClass::kAll, 1, false,
     STRIDE_SIGS(sig::kHeartbeat), "CiA 301 heartbeat (NMT state)"},
};
#undef STRIDE_SIGS

/// True when `node` is one of the nodes of class `c`.
constexpr bool in_class(NodeClass c, std::uint8_t node) noexcept {
  switch (c) {
    case NodeClass::kNone:
      return false;
    case NodeClass::kJoints:
      return joint_of_node(node) >= 0;
    case NodeClass::kImu:
      return node == kImuNode;
    case NodeClass::kFeet:
      return node == kFootLeftNode || node == kFootRightNode;
    case NodeClass::kAll:
      return node_index(node) >= 0;
  }
  return false;
}

/// The DBC text of the whole protocol (deterministic). Not RT-safe (allocates).
std::string generate_dbc();

}  // namespace stride::drivers::proto
