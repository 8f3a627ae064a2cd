#pragma once
/// @file
/// Emulation of every CAN node on the robot (DESIGN.md section 7, drivers/PROTOCOL.md),
/// speaking the Stride protocol (drivers/protocol.h) over any set of `CanBus`es laid
/// out by a `BusMap`: the 12 joint drives (8 leg joints + 4 foot roll/pitch drives),
/// the IMU and the two foot force sensors.
///
/// Behaviour of each node, as the real firmware of a drive / sensor would have it:
/// - NMT (per node or broadcast): boot-up heartbeat, pre-operational, operational,
///   stopped, reset node (also clears an e-stop latch); cyclic PDOs only when operational.
/// - Joint drives: JointConfig (RPDO2) accepted in any NMT state and echoed on TPDO2;
///   torque-enable handshake (kDisable -> kEnableRequest -> kEnabled -> kTorque);
///   commands (RPDO1) are latched at the next SYNC whose counter they carry and applied
///   from that SYNC on; |tau| clipped to min(config tau_max, rating) (kJsSaturated);
///   an optional first-order actuator lag (time constant actuator_lag_s) between the
///   latched torque and the torque the joint gets; no fresh command for
///   cmd_timeout_syncs SYNCs in kTorque -> kDamping (tau = -kd_safe qd) and an EMCY
///   kRpdoTimeout; kTorque while not enabled -> EMCY kCommandRejected; e-stop frame ->
///   torque off, kEstop latched, EMCY kEstopReceived; no SYNC for kHeartbeatTimeout_ms
///   (250 ms of simulated time, a master that died in a real-time run) in kTorque ->
///   kDamping and EMCY kHeartbeatLost (PROTOCOL.md section 4).
/// - On each SYNC every operational node samples the simulator at that instant and
///   sends its TPDOs (joint: JointState; IMU: gyro, accel, quaternion; foot: force,
///   moment), stamped with the SYNC counter.
/// - Every node sends a heartbeat every kHeartbeatPeriod_ms of simulated time.
/// - Node-level faults (NodeFault): a node going silent (transmits and receives
///   nothing: a dead transceiver; a silent drive times out into damping by itself),
///   a drive fault (kFault + EMCY kValveFault, torque off; recover with kDisable then
///   kEnableRequest after the fault window), a sensor fault (status bit kImuOk /
///   kFootOk cleared, EMCY kSensorFault).
///
/// The plant (NodeOptions::sensors, ::actuators; simhost/README.md "Plant"): sensor
/// noise, biases, quantisation, a drive's own differentiated and filtered velocity,
/// the AHRS's errors, foot F/T errors and a sample latency of whole periods; each
/// drive's torque passes a transport delay, a first- or second-order servo and torque
/// noise, at every integration step. Every effect is off at its field's default: the
/// ideal plant draws no random number and computes what the nodes did without one.
///
/// Foot drives (actuators 8..11): with point feet they have no model joint and report
/// q = qd = 0 and the torque the ground actually transmitted (after the CoP clamp); with
/// rigid feet (plant feet.model) they report the real ankle angle and rate. Joint values follow
/// core/model/robot_indices.h; IMU frame = torso frame; foot wrench in Ground axes.
///
/// Not real-time code (the simulator is not on the robot; Simbody allocates).

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/can_bus.h"
#include "stride/drivers/drive_node.h"
#include "stride/drivers/protocol.h"
#include "stride/simhost/plant.h"
#include "stride/simhost/world.h"

namespace stride::simhost {

/// A node-level fault active during [t_start_s, t_start_s + duration_s).
struct NodeFault {
  enum class Kind : std::uint8_t { kSilent = 0, kDriveFault, kSensorFault };
  Kind kind = Kind::kSilent;
  std::uint8_t node = 0;  ///< CANopen node id (proto::kAllNodes)
  double t_start_s = 0.0;
  double duration_s = 1e30;  ///< default: for the rest of the run
};

/// Options of the node emulation.
struct NodeOptions {
  /// Drive torque ratings [N m], actuator order (the clip before/with any JointConfig).
  std::array<double, drivers::proto::kNumJoints> tau_rating_Nm{};  ///< 0: from robot_params.h
  /// First-order actuator lag time constant [s] (0 = none), all 12 drives. In series
  /// after the plant's servo: the same as actuators.servo_order 1 with bandwidth_hz =
  /// 1 / (2 pi actuator_lag_s), updated before each step instead of after it.
  double actuator_lag_s = 0.0;
  /// The foot sensor's own contact threshold [N].
  double foot_contact_threshold_N = 30.0;
  /// What the sensors report and how the drives track (plant.h; defaults: exact, ideal).
  SensorPlant sensors{};
  ActuatorPlant actuators{};
  /// Seed of every sensor and drive random draw (one stream per node and quantity).
  std::uint64_t seed = 1;
};

/// One frame seen or sent by the emulation (for the log). tx: sent by a node.
struct FrameEvent {
  double t_s = 0.0;  ///< simulated time
  int bus = 0;       ///< bus index in the BusMap
  bool tx = false;   ///< true: sent by an emulated node; false: received from the master
  drivers::CanFrame frame{};
};

/// The emulated nodes of the whole robot. Not thread-safe; one thread drives it.
class NodeEmulator {
 public:
  /// `buses[b]` is bus b of `map` (non-owning; must outlive this). Not RT-safe.
  NodeEmulator(World& world, const drivers::BusMap& map, std::span<drivers::CanBus* const> buses,
               const NodeOptions& options = {});
  ~NodeEmulator();

  /// Sends the boot-up heartbeat of every node (call once after the buses are up).
  void boot();
  /// Reads every bus and handles everything pending: NMT, e-stop, configuration,
  /// commands, and each SYNC (latch commands, sample, send TPDOs, at the current
  /// simulated time). Returns the number of control periods the SYNC counter advanced
  /// by (0: no new SYNC; usually 1; more when SYNCs were lost). A SYNC counter seen on
  /// a second bus in the same period does not count again.
  int poll();
  /// Advances the world by n integration steps, updating the actuator lag each step
  /// and sending heartbeats that fall due.
  void advance_steps(std::int64_t n);
  /// Advances by one control period (2.5 ms).
  void advance_period();

  /// Sends the heartbeats that fell due by time t_s [s] on the caller's clock. Once
  /// called, heartbeats follow that clock only (SimSession uses its session clock, which
  /// runs on the hoist too, so a master's preflight sees heartbeats before the release);
  /// otherwise they follow simulated time in advance_steps(). The heartbeats are queued and
  /// sent by the next poll(), ahead of the answers to the SYNC it handles (a lockstep master
  /// then sees them in a fixed cycle, whatever the timing of the two processes).
  void service_heartbeats(double t_s);

  /// Adds a node-level fault (any time; takes effect when its window starts).
  void add_fault(const NodeFault& fault);
  /// Called for every frame received from or sent to a bus (e.g. to log it).
  void set_frame_tap(std::function<void(const FrameEvent&)> tap) { tap_ = std::move(tap); }

  /// The torque each drive currently gives (after clip, delay, servo, lag and noise), actuator order.
  [[nodiscard]] const std::array<double, drivers::proto::kNumJoints>& torque_applied() const {
    return tau_actual_;
  }
  /// Drive state of joint j (0..11).
  [[nodiscard]] drivers::proto::DriveState drive_state(int j) const { return drives_[j].node.state(); }
  /// NMT state of a node (by proto::node_index()).
  [[nodiscard]] drivers::proto::NmtState nmt_state(int node_index) const { return nodes_[node_index].nmt; }
  /// Number of SYNC periods handled.
  [[nodiscard]] std::uint64_t syncs() const { return syncs_; }
  /// Counter of the last SYNC (0 = none yet).
  [[nodiscard]] std::uint8_t last_sync_counter() const { return last_sync_; }
  /// True when the last SYNC counter has been seen on every bus (a lockstep driver over
  /// buses that deliver independently waits for this before integrating the period, so
  /// every node latches its command and samples at the same instant).
  [[nodiscard]] bool sync_seen_on_all_buses() const;
  /// True when the master has sent an NMT stop (or reset) to all nodes on every bus and
  /// no NMT start since (a master that shut down; stride-sim ends its run on it).
  [[nodiscard]] bool master_stopped() const;
  /// EMCYs sent so far.
  [[nodiscard]] std::uint64_t emcy_count() const { return emcy_count_; }
  /// Frames rejected by the nodes' decoders.
  [[nodiscard]] const drivers::proto::CodecCounters& codec() const { return codec_; }
  [[nodiscard]] World& world() { return world_; }

 private:
  struct Node {
    std::uint8_t id = 0;
    int bus = 0;
    drivers::proto::NmtState nmt = drivers::proto::NmtState::kBootUp;
    bool silent = false;
    bool sensor_fault = false;
  };
  struct Drive {
    drivers::DriveNode node;  ///< the protocol state (drivers/drive_node.h)
    bool saturated = false;
    double tau_target_Nm = 0.0;  ///< after the clip, before the lag
  };

  void handle(int bus, const drivers::CanFrame& f);
  void on_sync(int bus, std::uint8_t counter);
  void send(int node_index, const drivers::CanFrame& f);
  void emcy(int node_index, drivers::proto::EmcyCode code, std::uint32_t detail = 0);
  void heartbeat(int node_index);
  void nmt_command(int node_index, drivers::proto::NmtCommand c);
  void update_faults();
  void sync_loss_check();
  void update_targets();
  void apply_torques();
  void flush();
  // The plant (nodes.cc): sensor values of one SYNC and the drive servo.
  struct Measured;
  struct PlantState;
  void init_plant();
  void sample_plant(const GroundTruth& g, Measured& m);
  void drive_sample();
  void update_servos();

  World& world_;
  drivers::BusMap map_;
  std::array<drivers::CanBus*, drivers::kMaxBuses> buses_{};
  NodeOptions opt_;
  std::array<Node, drivers::proto::kNumNodes> nodes_{};
  std::array<Drive, drivers::proto::kNumJoints> drives_{};
  std::array<double, drivers::proto::kNumJoints> tau_actual_{};
  std::vector<NodeFault> faults_;
  std::array<std::vector<drivers::CanFrame>, drivers::kMaxBuses> tx_;
  std::array<drivers::CanFrame, 64> rx_{};
  std::function<void(const FrameEvent&)> tap_;
  drivers::proto::CodecCounters codec_{};
  std::uint8_t last_sync_ = 0;
  std::array<std::uint8_t, drivers::kMaxBuses> bus_sync_{};  ///< last SYNC counter per bus
  std::array<bool, drivers::kMaxBuses> bus_stopped_{};       ///< NMT stop to all seen on the bus
  std::uint8_t sampled_counter_ = 0;                         ///< SYNC counter of sample_
  GroundTruth sample_{};                                     ///< the world at that SYNC (shared by every bus)
  std::uint64_t syncs_ = 0;
  std::uint64_t emcy_count_ = 0;
  std::int64_t next_heartbeat_step_ = 0;
  std::int64_t heartbeat_steps_ = 200;
  bool external_heartbeat_clock_ = false;
  double last_sync_t_s_ = -1.0;  ///< world time of the last SYNC (-1: none yet)
  double next_heartbeat_s_ = 0.0;
  std::unique_ptr<PlantState> plant_;   ///< null: the ideal plant (no sensor or drive effect)
  std::unique_ptr<Measured> reported_;  ///< what the nodes report at sampled_counter_ (with plant_)
};

}  // namespace stride::simhost
