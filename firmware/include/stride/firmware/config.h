#pragma once
/// @file
/// The firmware's configuration file (JSON): bus map, node ids, calibration
/// offsets and signs, gains, limits, RT settings, the default v_des.
///
/// load_config() parses and validates the whole file and either returns a
/// FirmwareConfig or a ConfigError naming the line (and column) and the reason:
/// for a syntax error the line comes from the parser's byte offset; for a
/// semantic error (missing key, wrong type, value out of range, unknown key)
/// the error names the key path (JSON pointer, e.g. /nodes/3/id) and the line
/// where that value (or its parent object) stands. The format is documented in
/// firmware/README.md and firmware/config/stride-firmware.json.
///
/// NOT real-time safe: uses the heap, strings, files. Called once before the
/// RT thread starts.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stride/core/dcm/dcm_planner.h"
#include "stride/core/estimation/state_estimator.h"
#include "stride/core/gait/gait_config.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/standing.h"
#include "stride/core/supervisor/supervisor.h"

namespace stride::firmware {

inline constexpr int kNumJoints = stride::core::supervisor::kNumJoints;
inline constexpr int kNumFeet = stride::core::supervisor::kNumFeet;
inline constexpr int kMaxNodes = stride::core::supervisor::kMaxNodes;
inline constexpr int kMaxBuses = stride::core::supervisor::kMaxBuses;

/// Names of the 12 joint drives, in the core's actuator order
/// (core/model/robot_indices.h): what the configuration's "joint" keys accept.
inline constexpr std::array<const char*, kNumJoints> kJointNames = {
    "l_hip_x", "l_hip_y", "l_hip_z",     "l_knee",       "r_hip_x",     "r_hip_y",
    "r_hip_z", "r_knee",  "l_foot_roll", "l_foot_pitch", "r_foot_roll", "r_foot_pitch"};

/// Which CanBus implementation serves a bus.
enum class BusKind : std::uint8_t { kSocketCan, kVirtual, kInProcess };

struct BusConfig {
  std::string name;  ///< e.g. "can0"; also the SocketCAN interface or virtual bus name
  BusKind kind = BusKind::kSocketCan;
  std::uint32_t bitrate_bps = 1'000'000;  ///< documentation for the ip-link setup and the load budget
  bool fd = false;                        ///< CAN FD
};

enum class NodeKind : std::uint8_t { kJoint, kImu, kFoot };

struct NodeConfig {
  std::string name;
  NodeKind kind = NodeKind::kJoint;
  std::uint8_t id = 0;           ///< CANopen node id, 1..127, unique per bus
  std::uint8_t bus = 0;          ///< index into FirmwareConfig::buses
  std::uint8_t index = 0;        ///< joint 0..11 (actuator order) or foot 0 (left) / 1 (right)
  std::int64_t deadline_ns = 0;  ///< the supervisor's per-node data deadline
};

/// Per joint drive: calibration and limits. q = sign * (raw - offset);
/// the command sent is sign * tau.
struct JointConfig {
  double offset_rad = 0.0;
  double sign = 1.0;  ///< +1 or -1
  stride::core::supervisor::JointLimits limits{};
  double tau_cmd_max_Nm = 0.0;       ///< commands are clamped to this (<= limits.tau_max_Nm)
  double stand_kp_Nm_per_rad = 0.0;  ///< posture-hold gains (the stand adapter)
  double stand_kd_Nms_per_rad = 0.0;
  double safe_kd_Nms_per_rad = 0.0;  ///< damping in safe stop
};

struct RtConfig {
  int priority = 80;        ///< SCHED_FIFO priority 1..99
  int cpu = -1;             ///< CPU to pin the RT thread to; -1 = no affinity
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::uint32_t stack_prefault_bytes = 256 * 1024;
  bool require_rt = false;  ///< true: refuse to run (instead of degraded mode) when RT setup fails
  /// The loop wakes this long before each period, lets the active controller
  /// warm its caches (ModeController::warm), then spins to the period; 0 = off.
  /// Why: after a sleep the controller's tables and code are cold (2-core VM, the
  /// walk step replayed in real time: p50 18-52 -> 13 us with a 200 us lead).
  std::uint32_t warm_lead_us = 0;
};

/// Walk mode's step planner (the configuration's "walk.planner").
enum class WalkPlanner { kIcs, kDcm };

/// "ics" or "dcm".
[[nodiscard]] const char* walk_planner_name(WalkPlanner p) noexcept;

/// Walk mode: the gait state machine's tunables (core/gait, gait_config.h), the
/// step planner behind the gait's seam and the DCM planner's parameters; the
/// configuration's optional "walk" object (firmware/README.md).
struct WalkConfig : stride::core::gait::GaitConfig {
  WalkPlanner planner = WalkPlanner::kIcs;  ///< "walk.planner"
  stride::core::dcm::DcmConfig dcm{};       ///< "walk.dcm" (used with planner kDcm)
};
/// The state estimator's options (core/estimation); the optional "estimator" object.
using EstimatorConfig = stride::core::estimation::EstimatorConfig;
/// The low level's options (core/lowlevel); the optional "lowlevel" object.
using LowLevelConfig = stride::core::lowlevel::LowLevelConfig;
/// The ICS coordinator's tunables (core/policy); the optional "coordinator" object.
using CoordinatorConfig = stride::core::policy::CoordinatorConfig;
/// The standing controller's model (core/policy); the optional "standing" object.
using StandingConfig = stride::core::policy::StandingConfig;

struct FirmwareConfig {
  std::string source;                  ///< the file it came from
  std::int64_t period_ns = 2'500'000;  ///< control period (400 Hz)
  RtConfig rt{};
  std::vector<BusConfig> buses;
  std::vector<NodeConfig> nodes;
  std::array<JointConfig, kNumJoints> joints{};
  double v_des_mps = 0.56;     ///< default walking speed
  double v_des_min_mps = 0.0;  ///< operator set-points are clamped to [min, max]
  double v_des_max_mps = 1.2;
  double safe_stop_ramp_s = 0.5;     ///< torque ramp-down time in safe stop
  double preflight_s = 0.25;         ///< preflight must pass continuously this long
  double preflight_timeout_s = 5.0;  ///< preflight failing this long: stays refused, logs why
  /// A drive holds its last command for this many SYNCs without a fresh one, then damps and
  /// sends EMCY: a dead master is safe after this many periods ("supervisor", 1..40).
  int drive_cmd_timeout_syncs = 8;
  stride::core::supervisor::SupervisorLimits limits{};  ///< built from the file
  std::string control_socket = "/run/stride/ctl.sock";
  std::string log_path = "stride-firmware.log";
  std::uint32_t log_ring_records = 4096;  ///< power of two
  bool auto_stand = true;           ///< enable torque and stand when preflight passes (else wait for "stand")
  WalkConfig walk{};                ///< walk mode's gait state machine ("walk", optional)
  EstimatorConfig estimator{};      ///< walk and stand modes' estimator ("estimator", optional)
  LowLevelConfig lowlevel{};        ///< walk and stand modes' low level ("lowlevel", optional)
  CoordinatorConfig coordinator{};  ///< walk mode's ICS coordinator ("coordinator", optional)
  StandingConfig standing{};        ///< stand mode's standing controller ("standing", optional)
};

/// Why a file was refused.
struct ConfigError {
  std::string file;
  int line = 0;      ///< 1-based; 0 when unknown (file unreadable)
  int column = 0;    ///< 1-based; 0 when unknown
  std::string path;  ///< JSON pointer of the offending key ("" for syntax errors)
  std::string reason;
  /// "file:line:column: path: reason", the form compilers use.
  [[nodiscard]] std::string message() const;
};

struct ConfigResult {
  std::optional<FirmwareConfig> config;
  ConfigError error;  ///< meaningful when !config
};

/// Loads and validates a configuration file. Not RT-safe.
[[nodiscard]] ConfigResult load_config(const std::string& path);
/// Same, from text in memory (`name` is used in error messages). Not RT-safe.
[[nodiscard]] ConfigResult parse_config(const std::string& text, const std::string& name);

/// The configuration reference (markdown, one table per section: key, type,
/// default, range, unit, meaning), printed from the declaration tables the loader
/// reads with; firmware/README.md carries it between markers (a test compares).
/// Not RT-safe.
[[nodiscard]] std::string config_reference_markdown();

/// 1-based line and column of a byte offset in text. Not RT-safe (cheap, but off the RT path).
void line_column(const std::string& text, std::size_t byte_offset, int& line, int& column);

}  // namespace stride::firmware
