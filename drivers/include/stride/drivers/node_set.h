#pragma once
/// @file
/// MasterNodeSet: the master side of the Stride protocol over every bus of a
/// BusMap - per-node driver state, the NMT / configure / torque-enable
/// lifecycle of all nodes, freshness and fault counters, SYNC generation.
/// This is what a firmware (or a test master) drives once per cycle:
///
///     set.read(now_ns);                 // drain all buses, decode, freshness
///     ... controller uses set.sample() ...
///     set.write(tau_Nm, torque_on);     // commands + SYNC on every bus
///
/// Lifecycle (ros2_control shape, one state for the whole set):
///   kUnconfigured --configure()--> kConfiguring --all config acks--> kInactive
///   kInactive --activate()--> kStarting (NMT start) --all TPDOs fresh--> kEnabling
///     (JointControl::kEnableRequest) --all joints kEnabled--> kActive (kTorque)
///   kActive --deactivate()--> kInactive (kDisable)
///   any --a joint in kFault, stale beyond the limit, bus-off--> kFault (kDamping)
///   any --estop()--> kEstop (e-stop frame on every bus; latched)
/// configure(), activate(), deactivate(), estop() only set a request and are
/// RT-safe; the frames go out in the next write(). read(), write(), sample(),
/// health() are RT-safe (no heap, bounded work, non-blocking bus I/O).

#include <array>
#include <cstdint>
#include <span>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/can_bus.h"
#include "stride/drivers/protocol.h"

namespace stride::drivers {

enum class SetPhase : std::uint8_t {
  kUnconfigured = 0, kConfiguring, kInactive, kStarting, kEnabling, kActive, kFault, kEstop,
};
[[nodiscard]] const char* to_string(SetPhase p) noexcept;

/// Freshness and fault counters of one node (master view).
struct NodeHealth {
  std::uint64_t rx_ok = 0;            ///< frames decoded for this node
  std::uint64_t rx_rejected = 0;      ///< frames with this node's COB-ID that failed to decode
  std::uint64_t stale_cycles = 0;     ///< cycles where a cyclic frame was missing or old
  std::uint32_t consecutive_stale = 0;
  std::uint64_t emcy_count = 0;
  proto::EmcyCode last_emcy = proto::EmcyCode::kNoError;
  proto::NmtState nmt = proto::NmtState::kBootUp;   ///< from the last heartbeat
  std::int64_t last_rx_ns = 0;
  bool fresh = false;                 ///< every cyclic frame of this node answered the last SYNC
  bool config_acked = false;          ///< joints: JointConfig echo matched
};

/// The latest decoded values of every node (physical units, see protocol.h).
struct NodeSample {
  std::array<proto::JointState, proto::kNumJoints> joints{};
  proto::ImuGyro imu_gyro{};
  proto::ImuAccel imu_accel{};
  proto::ImuQuat imu_quat{};
  std::array<proto::FootForce, proto::kNumFeet> foot_force{};
  std::array<proto::FootMoment, proto::kNumFeet> foot_moment{};
  std::uint8_t sync_counter = 0;      ///< counter of the last SYNC sent
};

struct NodeSetOptions {
  proto::JointConfig joint_config{};  ///< sent to every joint in kConfiguring (config_id set by the set)
  std::uint32_t stale_limit_cycles = 3;     ///< consecutive stale cycles of a node -> kFault (in kActive)
  std::uint32_t config_resend_cycles = 20;  ///< resend unacked JointConfig every N cycles
  std::uint32_t enable_confirm_cycles = 2;  ///< cycles every joint must report kEnabled
  bool track_heartbeats = true;
};

class MasterNodeSet {
 public:
  static constexpr std::size_t kRxBatch = 64;

  /// `buses[b]` is bus b of `map` (non-owning, must outlive the set). Not RT-safe.
  MasterNodeSet(const BusMap& map, std::span<CanBus* const> buses, const NodeSetOptions& opt);

  // ---- lifecycle requests (RT-safe; act in the next write()) ----
  void configure() noexcept;
  void activate() noexcept;
  void deactivate() noexcept;
  void estop(std::uint8_t reason) noexcept;
  /// Clears kFault back to kInactive (drives must be re-enabled). RT-safe.
  void clear_fault() noexcept;

  // ---- cycle (RT-safe) ----
  /// Drains every bus (bounded), decodes, updates sample/health. `now_ns` stamps nodes.
  void read(std::int64_t now_ns) noexcept;
  /// Evaluates freshness of the cycle just read, advances the lifecycle, sends
  /// the commands (tau_Nm in actuator order; used only in kActive with
  /// torque_on) and then SYNC on every bus.
  void write(std::span<const double, proto::kNumJoints> tau_Nm, bool torque_on) noexcept;

  [[nodiscard]] SetPhase phase() const noexcept { return phase_; }
  [[nodiscard]] const NodeSample& sample() const noexcept { return sample_; }
  [[nodiscard]] const NodeHealth& health(int node_index) const noexcept {
    return health_[static_cast<std::size_t>(node_index)];
  }
  [[nodiscard]] const proto::CodecCounters& codec_counters() const noexcept { return codec_; }
  /// Frames that write() could not queue (all buses).
  [[nodiscard]] std::uint64_t tx_failures() const noexcept { return tx_failures_; }
  /// True when every node answered the last SYNC with all its cyclic frames.
  [[nodiscard]] bool all_fresh() const noexcept;
  /// True when every node has sent all its cyclic frames answering the last
  /// SYNC (so a lockstep master may start the next cycle). RT-safe.
  [[nodiscard]] bool cycle_complete() const noexcept;
  /// Bit b set: bus b reported bus-off in the last read().
  [[nodiscard]] std::uint32_t bus_off_mask() const noexcept { return bus_off_mask_; }
  /// Frames received during the last read() (for logs), in arrival order per bus.
  [[nodiscard]] std::span<const CanFrame> last_rx() const noexcept {
    return {rx_log_.data(), rx_log_n_};
  }

 private:
  void handle(const CanFrame& f, std::int64_t now_ns) noexcept;
  void send(int bus, const CanFrame& f) noexcept;
  void flush() noexcept;

  BusMap map_;
  std::array<CanBus*, kMaxBuses> buses_{};
  NodeSetOptions opt_;
  SetPhase phase_ = SetPhase::kUnconfigured;
  SetPhase requested_ = SetPhase::kUnconfigured;
  bool estop_req_ = false;
  std::uint8_t estop_reason_ = 0;
  bool first_in_phase_ = true;
  std::uint32_t phase_cycles_ = 0;
  std::uint32_t enabled_cycles_ = 0;
  std::uint8_t sync_counter_ = 0;     // last SYNC sent (0 = none yet)
  std::uint16_t config_id_ = 0x5A01;
  NodeSample sample_{};
  std::array<NodeHealth, proto::kNumNodes> health_{};
  std::array<std::uint8_t, proto::kNumNodes> got_mask_{};   // cyclic frames of this SYNC seen (bits)
  proto::CodecCounters codec_{};
  std::uint64_t tx_failures_ = 0;
  std::uint32_t bus_off_mask_ = 0;
  std::array<std::array<CanFrame, 32>, kMaxBuses> tx_{};
  std::array<std::uint32_t, kMaxBuses> tx_n_{};
  std::array<CanFrame, kRxBatch> rx_{};
  std::array<CanFrame, 256> rx_log_{};
  std::size_t rx_log_n_ = 0;
};

/// Bit mask of the cyclic frames a node sends after each SYNC (joint: 1, IMU: 3
/// frames, foot: 2) - all bits set = complete. RT-safe.
[[nodiscard]] constexpr std::uint8_t cyclic_mask(std::uint8_t node) noexcept {
  if (proto::joint_of_node(node) >= 0) return 0x1;
  if (node == proto::kImuNode) return 0x7;
  if (node == proto::kFootLeftNode || node == proto::kFootRightNode) return 0x3;
  return 0;
}

}  // namespace stride::drivers
