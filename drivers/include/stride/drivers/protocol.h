#pragma once
/// @file
/// The Stride CAN protocol (spec: drivers/PROTOCOL.md; DBC: drivers/stride.dbc,
/// generated from the same tables by tools/busload's stride-dbc). CANopen
/// conventions (CiA 301 predefined connection set): 11-bit ids, little-endian
/// scaled fixed-point fields, synchronous PDOs that take effect at the next SYNC.
///
/// Everything here is pure: no I/O, no heap, no exceptions; every function is
/// real-time safe. Decoders reject malformed frames (wrong id, DLC, flags,
/// reserved raw values, out-of-range values) with a DecodeError and count them
/// in a CodecCounters; they never read past frame.len.
///
/// Units: rad, rad/s, N m, N, m/s^2; frames: joint values in the joint's own
/// sign convention (core/model robot_indices.h); IMU values in the IMU frame
/// (= torso frame); foot wrench in the foot sensor frame (= Ground axes at the
/// point foot on this robot, see PROTOCOL.md).

#include <array>
#include <cstdint>
#include <optional>

#include "stride/core/model/robot_indices.h"
#include "stride/drivers/can_frame.h"

namespace stride::drivers::proto {

// ---------------------------------------------------------------------------
// Node ids (CANopen node-id 1..127)
// ---------------------------------------------------------------------------

/// Number of joint drives. Joint node id = actuator index + 1 (robot_indices.h order:
/// L hip x,y,z, L knee, R hip x,y,z, R knee, L foot roll, L foot pitch, R foot roll, R foot pitch).
inline constexpr int kNumJoints = core::model::kNumActuators;  ///< 12
inline constexpr std::uint8_t kFirstJointNode = 1;             ///< joints are nodes 1..12
inline constexpr std::uint8_t kImuNode = 0x20;                 ///< 32
inline constexpr std::uint8_t kFootLeftNode = 0x21;            ///< 33
inline constexpr std::uint8_t kFootRightNode = 0x22;           ///< 34
inline constexpr int kNumFeet = 2;
/// Every node on the robot, in canonical order (joints, IMU, left foot, right foot).
inline constexpr int kNumNodes = kNumJoints + 1 + kNumFeet;  ///< 15
inline constexpr std::array<std::uint8_t, kNumNodes> kAllNodes = {
    1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, kImuNode, kFootLeftNode, kFootRightNode};

/// Node id of joint (actuator) index 0..11.
constexpr std::uint8_t joint_node(int joint) noexcept {
  return static_cast<std::uint8_t>(kFirstJointNode + joint);
}
/// Joint index of a node id, or -1.
constexpr int joint_of_node(std::uint8_t node) noexcept {
  return (node >= kFirstJointNode && node < kFirstJointNode + kNumJoints) ? node - kFirstJointNode : -1;
}
/// Foot node of side 0 (left) / 1 (right).
constexpr std::uint8_t foot_node(int side) noexcept { return side == 0 ? kFootLeftNode : kFootRightNode; }
/// Index of a node in kAllNodes, or -1 if it is not a Stride node.
constexpr int node_index(std::uint8_t node) noexcept {
  for (int i = 0; i < kNumNodes; ++i)
    if (kAllNodes[static_cast<std::size_t>(i)] == node) return i;
  return -1;
}
/// Name of a node ("L_HIP_X", "IMU", ...), static storage; "?" for unknown.
[[nodiscard]] const char* node_name(std::uint8_t node) noexcept;

// ---------------------------------------------------------------------------
// COB-IDs (CiA 301 predefined connection set, 11-bit)
// ---------------------------------------------------------------------------

inline constexpr std::uint32_t kCobNmt = 0x000;            ///< NMT node control, master -> all
inline constexpr std::uint32_t kCobEstop = 0x001;          ///< Stride emergency stop, highest data priority
inline constexpr std::uint32_t kCobSync = 0x080;           ///< SYNC, master -> all
inline constexpr std::uint32_t kCobEmcyBase = 0x080;       ///< EMCY = 0x080 + node
inline constexpr std::uint32_t kCobTpdo1Base = 0x180;      ///< TPDO1 = 0x180 + node (node -> master)
inline constexpr std::uint32_t kCobRpdo1Base = 0x200;      ///< RPDO1 = 0x200 + node (master -> node)
inline constexpr std::uint32_t kCobTpdo2Base = 0x280;      ///< TPDO2
inline constexpr std::uint32_t kCobRpdo2Base = 0x300;      ///< RPDO2
inline constexpr std::uint32_t kCobTpdo3Base = 0x380;      ///< TPDO3
inline constexpr std::uint32_t kCobHeartbeatBase = 0x700;  ///< heartbeat = 0x700 + node

// Which PDO carries what:
//   joint:  TPDO1 JointState (cyclic, after SYNC), RPDO1 JointCommand (cyclic,
//           effective at next SYNC), RPDO2 JointConfig (configure), TPDO2 JointConfig echo (ack)
//   IMU:    TPDO1 ImuGyro, TPDO2 ImuAccel, TPDO3 ImuQuat (cyclic, after SYNC)
//   foot:   TPDO1 FootForce, TPDO2 FootMoment (cyclic, after SYNC)
constexpr std::uint32_t cob_joint_state(std::uint8_t node) noexcept { return kCobTpdo1Base + node; }
constexpr std::uint32_t cob_joint_command(std::uint8_t node) noexcept { return kCobRpdo1Base + node; }
constexpr std::uint32_t cob_joint_config(std::uint8_t node) noexcept { return kCobRpdo2Base + node; }
constexpr std::uint32_t cob_joint_config_ack(std::uint8_t node) noexcept { return kCobTpdo2Base + node; }
constexpr std::uint32_t cob_imu_gyro() noexcept { return kCobTpdo1Base + kImuNode; }
constexpr std::uint32_t cob_imu_accel() noexcept { return kCobTpdo2Base + kImuNode; }
constexpr std::uint32_t cob_imu_quat() noexcept { return kCobTpdo3Base + kImuNode; }
constexpr std::uint32_t cob_foot_force(std::uint8_t node) noexcept { return kCobTpdo1Base + node; }
constexpr std::uint32_t cob_foot_moment(std::uint8_t node) noexcept { return kCobTpdo2Base + node; }
constexpr std::uint32_t cob_emcy(std::uint8_t node) noexcept { return kCobEmcyBase + node; }
constexpr std::uint32_t cob_heartbeat(std::uint8_t node) noexcept { return kCobHeartbeatBase + node; }

// ---------------------------------------------------------------------------
// Scalings (physical = raw * scale). Raw int16 -32768 (0x8000) is reserved
// ("not available") and rejected by every decoder.
// ---------------------------------------------------------------------------

inline constexpr double kScaleAngle_rad = 1e-4;           ///< int16: +/-3.2767 rad
inline constexpr double kScaleJointVel_radps = 1e-3;      ///< int16: +/-32.767 rad/s
inline constexpr double kScaleTorque_Nm = 0.02;           ///< int16: +/-655.34 N m
inline constexpr double kScaleGyro_radps = 1e-3;          ///< int16: +/-32.767 rad/s
inline constexpr double kScaleAccel_mps2 = 5e-3;          ///< int16: +/-163.835 m/s^2 (16.7 g)
inline constexpr double kScaleQuat = 1.0 / 16384.0;       ///< int16: 2^-14, 1.0 exact
inline constexpr double kScaleForce_N = 0.1;              ///< int16: +/-3276.7 N
inline constexpr double kScaleMoment_Nm = 0.01;           ///< int16: +/-327.67 N m
inline constexpr double kScaleConfigTorque_Nm = 0.1;      ///< uint16: 0..6553.5 N m
inline constexpr double kScaleConfigDamping_Nmspr = 0.1;  ///< uint16: 0..6553.5 N m s/rad
inline constexpr std::int16_t kRawNotAvailable = INT16_MIN;

/// Quaternion norm accepted by the decoder: | |q| - 1 | <= this.
inline constexpr double kQuatNormTolerance = 0.01;

// ---------------------------------------------------------------------------
// Message structs (physical units)
// ---------------------------------------------------------------------------

/// NMT states as reported in the heartbeat (CiA 301).
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

/// NMT commands (CiA 301), byte 0 of the NMT frame.
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,  ///< -> operational (cyclic PDOs run)
  kStop = 0x02,   ///< -> stopped (drive torque off, valves to safe)
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,  ///< also clears a latched e-stop
  kResetCommunication = 0x82,
};

/// Joint command control word (RPDO1 byte 6): the torque-enable handshake.
enum class JointControl : std::uint8_t {
  kDisable = 0,        ///< torque off (valve to its safe position); tau ignored
  kEnableRequest = 1,  ///< ask the drive to enable; tau must be 0
  kTorque = 2,         ///< apply tau_Nm (only in drive state kEnabled/kTorque)
  kDamping = 3,        ///< safe stop: the drive applies -kd_safe * qd itself, tau ignored
};
inline constexpr std::uint8_t kJointControlMax = 3;

/// Joint drive state (JointState byte 6, bits 0..2).
enum class DriveState : std::uint8_t {
  kDisabled = 0,  ///< torque off; waits for kEnableRequest
  kEnabled = 1,   ///< enable accepted, zero torque, accepts kTorque
  kTorque = 2,    ///< applying commanded torque
  kDamping = 3,   ///< safe stop damping
  kFault = 4,     ///< fault latched (see EMCY); torque off; needs kDisable then kEnableRequest
  kEstop = 5,     ///< e-stop latched; torque off; needs NMT reset node
};
inline constexpr std::uint8_t kDriveStateMax = 5;

/// JointState byte 6 flag bits (bits 3..7).
enum JointStateFlags : std::uint8_t {
  kJsPressureOk = 1u << 3,  ///< hydraulic supply pressure in range
  kJsSaturated = 1u << 4,   ///< commanded torque clipped to tau_max
  kJsCmdStale = 1u << 5,    ///< no fresh command at the last SYNC (held or safe)
  kJsLimit = 1u << 6,       ///< at a position limit
  kJsReserved7 = 1u << 7,   ///< must be 0
};

/// SYNC (0x080, DLC 1): CiA 301 SYNC with counter 1..240.
struct Sync {
  std::uint8_t counter = 1;  ///< 1..kSyncCounterMax, then wraps to 1
};
inline constexpr std::uint8_t kSyncCounterMax = 240;
/// Next SYNC counter after c (1..240 wrapping). RT-safe.
constexpr std::uint8_t next_sync_counter(std::uint8_t c) noexcept {
  return c >= kSyncCounterMax ? 1 : static_cast<std::uint8_t>(c + 1);
}

/// Joint command (RPDO1 0x200+node, DLC 8), master -> joint drive, effective at the next SYNC.
struct JointCommand {
  double tau_Nm = 0.0;        ///< feed-forward joint torque
  double q_des_rad = 0.0;     ///< desired angle (drive-side monitoring / impedance, see spec)
  double qd_des_radps = 0.0;  ///< desired velocity
  JointControl control = JointControl::kDisable;
  std::uint8_t sync_counter = 0;  ///< SYNC counter of the cycle this command was computed in
};

/// Joint state (TPDO1 0x180+node, DLC 8), joint drive -> master, sampled at SYNC.
struct JointState {
  double q_rad = 0.0;
  double qd_radps = 0.0;
  double tau_Nm = 0.0;  ///< measured joint torque (from the load cell / pressures)
  DriveState state = DriveState::kDisabled;
  std::uint8_t flags = 0;         ///< JointStateFlags (bits 3..6)
  std::uint8_t sync_counter = 0;  ///< counter of the SYNC at which it was sampled
};

/// Joint configuration (RPDO2 0x300+node, DLC 8), master -> drive in pre-operational;
/// the drive echoes it unchanged on TPDO2 0x280+node once applied (the configure ack).
struct JointConfig {
  double tau_max_Nm = 0.0;             ///< torque clip, > 0
  double kd_safe_Nmspr = 0.0;          ///< damping used in kDamping and on command timeout
  std::uint8_t cmd_timeout_syncs = 2;  ///< SYNCs without a fresh command -> kDamping (1..250)
  std::uint8_t flags = 0;              ///< reserved, 0
  std::uint16_t config_id = 0;         ///< chosen by the master, echoed, identifies the set
};

/// IMU angular rate (TPDO1 0x1A0, DLC 8), IMU frame.
struct ImuGyro {
  std::array<double, 3> w_I_radps{};  ///< angular velocity of the IMU in inertial space, IMU axes
  std::uint8_t status = 0;            ///< ImuStatus bits
  std::uint8_t sync_counter = 0;
};
/// IMU specific force (TPDO2 0x2A0, DLC 8): reads +9.81 m/s^2 along up when at rest.
struct ImuAccel {
  std::array<double, 3> f_I_mps2{};
  std::uint8_t status = 0;
  std::uint8_t sync_counter = 0;
};
/// IMU orientation (TPDO3 0x3A0, DLC 8): quaternion q_WI (w, x, y, z), IMU frame in World.
struct ImuQuat {
  std::array<double, 4> q_WI{1.0, 0.0, 0.0, 0.0};
};
enum ImuStatus : std::uint8_t {
  kImuOk = 1u << 0,         ///< the sensor is healthy
  kImuSaturated = 1u << 1,  ///< a channel clipped
  kImuAligning = 1u << 2,   ///< orientation filter not converged yet
};

/// Foot sensor force (TPDO1 0x180+node, DLC 8): force of the ground on the foot, sensor frame.
struct FootForce {
  std::array<double, 3> f_N{};
  std::uint8_t status = 0;  ///< FootStatus bits
  std::uint8_t sync_counter = 0;
};
/// Foot sensor moment (TPDO2 0x280+node, DLC 8): moment about the sensor origin, sensor frame.
struct FootMoment {
  std::array<double, 3> tau_Nm{};
  std::uint8_t status = 0;
  std::uint8_t sync_counter = 0;
};
enum FootStatus : std::uint8_t {
  kFootOk = 1u << 0,
  kFootSaturated = 1u << 1,
  kFootContact = 1u << 2,  ///< the sensor's own threshold (fz > 30 N) says "in contact"
};

/// Heartbeat (0x700+node, DLC 1), every node at kHeartbeatPeriod_ms.
struct Heartbeat {
  NmtState state = NmtState::kBootUp;
};
inline constexpr std::uint32_t kHeartbeatPeriod_ms = 100;
inline constexpr std::uint32_t kHeartbeatTimeout_ms = 250;  ///< consumer time

/// NMT node control (0x000, DLC 2).
struct Nmt {
  NmtCommand command = NmtCommand::kStart;
  std::uint8_t node = 0;  ///< 0 = all nodes
};

/// EMCY error codes (CiA 301 classes; 0xFFxx manufacturer-specific, CiA 408-flavoured).
enum class EmcyCode : std::uint16_t {
  kNoError = 0x0000,  ///< error reset / no error
  kGeneric = 0x1000,
  kOverTemperature = 0x4210,
  kSupplyVoltage = 0x3100,
  kHardware = 0x5000,
  kSoftware = 0x6000,
  kCanOverrun = 0x8110,  ///< CAN receive overrun
  kCanErrorPassive = 0x8120,
  kHeartbeatLost = 0x8130,  ///< life guard / heartbeat (or SYNC) consumer error
  kBusOffRecovered = 0x8140,
  kPdoLength = 0x8210,    ///< PDO not processed: length error
  kRpdoTimeout = 0x8250,  ///< command not fresh for cmd_timeout_syncs SYNCs
  kPressureLow = 0xFF01,  ///< hydraulic supply pressure low
  kValveFault = 0xFF02,   ///< servo valve spool / driver fault
  kPositionLimit = 0xFF03,
  kTorqueLimit = 0xFF04,
  kSensorFault = 0xFF05,      ///< encoder / load cell / IMU / force sensor
  kEnableRefused = 0xFF06,    ///< torque-enable handshake refused
  kEstopReceived = 0xFF07,    ///< emergency stop frame received
  kCommandRejected = 0xFF08,  ///< kTorque while not enabled, or malformed command
};

/// EMCY (0x080+node, DLC 8): code (u16), CiA 301 error register (u8),
/// Stride: byte 3 = DriveState (or NmtState for sensors), bytes 4..7 = detail (u32).
struct Emcy {
  EmcyCode code = EmcyCode::kNoError;
  std::uint8_t error_register = 0;  ///< CiA 301 object 1001h bits
  std::uint8_t state = 0;
  std::uint32_t detail = 0;
};

/// Emergency stop (0x001, DLC 4): [0xE5, 0x1A, reason, source]. Every node drops
/// torque (valves safe), latches DriveState::kEstop, and stays until NMT reset node.
struct Estop {
  std::uint8_t reason = 0;  ///< EstopReason
  std::uint8_t source = 0;  ///< node id of the sender (0 = master)
};
inline constexpr std::uint8_t kEstopMagic0 = 0xE5;
inline constexpr std::uint8_t kEstopMagic1 = 0x1A;  ///< = ~0xE5
enum EstopReason : std::uint8_t {
  kEstopOperator = 1,
  kEstopSupervisor = 2,  ///< the firmware's safety supervisor
  kEstopFall = 3,
  kEstopCommLoss = 4,
  kEstopTest = 0xFF,
};

// ---------------------------------------------------------------------------
// Decode errors and counters
// ---------------------------------------------------------------------------

enum class DecodeError : std::uint8_t {
  kOk = 0,
  kUnknownId,  ///< no Stride message has this COB-ID (or wrong node for the message)
  kWrongDlc,   ///< data length differs from the message's DLC
  kBadFlags,   ///< any flag set (extended id, RTR, FD, BRS, error, unknown): Stride frames are classic 11-bit
               ///< data frames
  kOutOfRange,  ///< a raw value is reserved (0x8000) or a decoded value leaves its range
  kBadEnum,     ///< an enumerated field (control, state, NMT command) is unknown
  kBadMagic,    ///< e-stop magic bytes wrong
  kWrongType,   ///< the frame is a valid Stride message, but not the one asked for
};
inline constexpr int kNumDecodeErrors = 8;
[[nodiscard]] const char* to_string(DecodeError e) noexcept;

enum class EncodeError : std::uint8_t {
  kOk = 0,
  kNonFinite,   ///< NaN or Inf
  kOutOfRange,  ///< the value is not representable (|raw| > 32767 etc.)
  kBadNode,     ///< the node id is not valid for this message
  kBadEnum,
};

/// Counts of decode outcomes. RT-safe (plain counters).
struct CodecCounters {
  std::array<std::uint64_t, kNumDecodeErrors> by_error{};  ///< index = DecodeError
  [[nodiscard]] std::uint64_t ok() const noexcept { return by_error[0]; }
  [[nodiscard]] std::uint64_t rejected() const noexcept;
  void count(DecodeError e) noexcept { ++by_error[static_cast<std::size_t>(e)]; }
};

// ---------------------------------------------------------------------------
// Encoders: fill `out` (id, len, flags, data); return kOk or an error (then
// `out` is unspecified). RT-safe.
// ---------------------------------------------------------------------------

[[nodiscard]] EncodeError encode(const Sync& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const JointCommand& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const JointState& m, CanFrame& out) noexcept;
/// ack = false: RPDO2 (master -> node); ack = true: TPDO2 echo (node -> master).
[[nodiscard]] EncodeError encode(std::uint8_t node, const JointConfig& m, bool ack, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(const ImuGyro& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(const ImuAccel& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(const ImuQuat& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const FootForce& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const FootMoment& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const Heartbeat& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(const Nmt& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(std::uint8_t node, const Emcy& m, CanFrame& out) noexcept;
[[nodiscard]] EncodeError encode(const Estop& m, CanFrame& out) noexcept;

// ---------------------------------------------------------------------------
// Decoding: classify any frame, then decode into the matching struct.
// ---------------------------------------------------------------------------

/// Kind of a Stride message, from its COB-ID alone.
enum class MsgKind : std::uint8_t {
  kUnknown = 0,
  kNmt,
  kEstop,
  kSync,
  kEmcy,
  kJointCommand,
  kJointState,
  kJointConfig,
  kJointConfigAck,
  kImuGyro,
  kImuAccel,
  kImuQuat,
  kFootForce,
  kFootMoment,
  kHeartbeat,
};
inline constexpr int kNumMsgKinds = 15;
[[nodiscard]] const char* to_string(MsgKind k) noexcept;

/// What a COB-ID means: the message kind and the node it concerns (0 for NMT, e-stop, SYNC).
struct MsgId {
  MsgKind kind = MsgKind::kUnknown;
  std::uint8_t node = 0;
};
/// Classifies an 11-bit COB-ID. RT-safe.
[[nodiscard]] MsgId classify(std::uint32_t cob_id) noexcept;
/// The DLC every Stride message of a kind has (0 for kUnknown... and SYNC has 1).
[[nodiscard]] std::uint8_t dlc_of(MsgKind k) noexcept;

/// A decoded message of any kind (tagged union; trivially copyable).
struct Message {
  MsgId id;
  union {
    Sync sync;
    JointCommand joint_command;
    JointState joint_state;
    JointConfig joint_config;  ///< kJointConfig and kJointConfigAck
    ImuGyro imu_gyro;
    ImuAccel imu_accel;
    ImuQuat imu_quat;
    FootForce foot_force;
    FootMoment foot_moment;
    Heartbeat heartbeat;
    Nmt nmt;
    Emcy emcy;
    Estop estop;
  };
  Message() noexcept : sync{} {}
};

/// Decodes any Stride frame. On error `out` is unspecified; if `counters` is
/// given the outcome is counted. RT-safe, never reads past frame.len, never UB.
[[nodiscard]] DecodeError decode(const CanFrame& frame, Message& out,
                                 CodecCounters* counters = nullptr) noexcept;

/// Typed decoders: check that the frame is exactly this message (kWrongType
/// otherwise), then decode. `node` receives the node id where there is one.
[[nodiscard]] DecodeError decode(const CanFrame& f, Sync& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, JointCommand& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, JointState& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, JointConfig& out, bool& ack) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, ImuGyro& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, ImuAccel& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, ImuQuat& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, FootForce& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, FootMoment& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, Heartbeat& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, Nmt& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, std::uint8_t& node, Emcy& out) noexcept;
[[nodiscard]] DecodeError decode(const CanFrame& f, Estop& out) noexcept;

}  // namespace stride::drivers::proto
