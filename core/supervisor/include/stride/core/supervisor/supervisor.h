#pragma once
/// @file
/// The safety supervisor's pure checks (DESIGN.md section 2).
///
/// The firmware gathers, every cycle, what it knows about the robot (the
/// freshness of every CAN node, the decoded measurements, the torques the
/// controller wants to send, the loop's overrun count, bus-off flags, the
/// e-stop) into a SupervisorInputs and asks check() for a Verdict. A verdict
/// other than kNone sends the firmware to safe stop in the same cycle; the
/// Supervisor class latches the first trip with its cycle, time and detail.
///
/// Two grades of response. A fault that makes standing impossible (e-stop,
/// bus-off, a node's emergency, an insane or limit-breaking value, a fall, a
/// node silent past its stop bound) is a trip: safe stop. A fault that persists
/// but still allows standing is a controlled stop (degraded()): the walk
/// finishes its step, slows to a stop and hands over to stand. Those are a
/// node's data older than its hold deadline but within its stop bound
/// (node_stop_deadline_ns: the held sample is still used), and a node whose
/// samples are held in more than held_fraction_stop of the cycles (a lossy bus
/// that stays within the hold bound). The Supervisor class latches the first.
///
/// Everything here is real-time safe: plain data, no heap, no system calls,
/// bounded loops over fixed-size arrays.

#include <array>
#include <cstdint>

#include "stride/core/model/robot_indices.h"
#include "stride/core/status.h"

namespace stride::core::supervisor {

inline constexpr int kNumJoints =
    model::kNumActuators;  ///< joint drives: 8 joints + 4 foot roll/pitch actuators
inline constexpr int kMaxNodes =
    16;  ///< CAN nodes the supervisor can watch (12 drives + IMU + 2 feet + spare)
inline constexpr int kMaxBuses = model::kMaxCanBuses;  ///< CAN buses
inline constexpr int kNumFeet = 2;                     ///< foot force sensors (0 left, 1 right)

/// Why the supervisor tripped. Values appear in logs: never renumber.
enum class Reason : std::uint8_t {
  kNone = 0,
  kEStop = 1,             ///< operator or hardware e-stop
  kBusOff = 2,            ///< a CAN bus went bus-off (detail.index = bus)
  kNodeStale = 3,         ///< a node's data is older than its deadline, or never seen (index = node)
  kNodeFault = 4,         ///< a node reported an emergency (EMCY) (index = node)
  kNonFinite = 5,         ///< NaN/Inf in a measurement or a command (index = channel, see Channel)
  kOutOfRange = 6,        ///< a measurement is outside its plausible range (index = channel)
  kJointLimit = 7,        ///< a joint position is outside its limits (index = joint)
  kTorqueLimit = 8,       ///< measured or commanded torque beyond its limit (index = joint)
  kOverruns = 9,          ///< too many consecutive cycle overruns
  kTilt = 10,             ///< torso tilt beyond the fall threshold
  kControllerFault = 11,  ///< the mode's controller returned an error status
  kPreflight = 12,        ///< preflight failed (the firmware never enabled torque)
  kNodeLossy = 13,        ///< a node's samples are held too often (index = node; value = held fraction)
};

/// Short name of a reason, static storage (for logs off the RT thread).
[[nodiscard]] const char* to_string(Reason r) noexcept;

/// Channel numbering for kNonFinite / kOutOfRange details: which measurement.
/// Joint channels are base + joint index.
enum Channel : std::uint8_t {
  kChJointQ = 0,      ///< + joint: position
  kChJointQd = 16,    ///< + joint: velocity
  kChJointTau = 32,   ///< + joint: measured torque
  kChTauCmd = 48,     ///< + joint: commanded torque
  kChImuQuat = 64,    ///< IMU orientation quaternion (norm)
  kChImuGyro = 65,    ///< IMU angular rate
  kChImuAcc = 66,     ///< IMU specific force
  kChFootForce = 70,  ///< + foot: normal force
};

/// What is known about one CAN node this cycle.
struct NodeHealth {
  std::int64_t last_rx_ns = 0;         ///< monotonic time of the node's last valid data frame
  bool seen = false;                   ///< at least one valid data frame since activation
  bool emcy = false;                   ///< the node reported an emergency since activation
  std::int64_t last_heartbeat_ns = 0;  ///< monotonic time of the node's last heartbeat
  bool heartbeat_seen = false;         ///< a heartbeat arrived since activation (preflight needs it)
  std::uint32_t held_cycles = 0;       ///< cycles without new data since activation (a held value was used)
  std::uint32_t rejected = 0;          ///< implausible samples rejected since activation (treated as lost)
};

/// Per-joint-drive limits. Angles in the joint's calibrated frame.
struct JointLimits {
  double q_min_rad = -3.2;
  double q_max_rad = 3.2;
  double qd_max_radps = 20.0;  ///< |qd| above this is implausible (kOutOfRange)
  double tau_max_Nm = 300.0;   ///< |measured torque| above this trips kTorqueLimit
};

/// The supervisor's limits: immutable after configuration.
struct SupervisorLimits {
  int num_nodes = 0;                                       ///< nodes watched, <= kMaxNodes
  std::array<std::int64_t, kMaxNodes> node_deadline_ns{};  ///< per node: max data age
  /// Per node: data older than node_deadline_ns but not older than this asks for a
  /// controlled stop into stand (degraded()), not a trip; older trips kNodeStale.
  /// <= node_deadline_ns (0): no grade, stale is a trip at node_deadline_ns.
  std::array<std::int64_t, kMaxNodes> node_stop_deadline_ns{};
  /// A node held in more than this fraction of the cycles (exponential average over
  /// held_fraction_tau_s) asks for a controlled stop; 0 = off.
  double held_fraction_stop = 0.0;
  double held_fraction_tau_s = 0.5;
  std::array<JointLimits, kNumJoints> joints{};
  /// A command |tau_cmd| > tau_cmd_trip_factor * tau_max_Nm trips kTorqueLimit
  /// (commands up to tau_max are normal, the firmware clamps between the two).
  double tau_cmd_trip_factor = 1.5;
  /// A measurement |tau_meas| > tau_meas_trip_factor * tau_max_Nm trips kTorqueLimit: a drive
  /// held at its rating reports the rating plus its torque sensing noise, which is no fault.
  double tau_meas_trip_factor = 1.1;
  double gyro_max_radps = 20.0;                     ///< per axis
  double acc_max_mps2 = 160.0;                      ///< per axis (16 g)
  double quat_norm_tol = 0.05;                      ///< | |q| - 1 | above this is implausible
  double foot_force_min_N = -100.0;                 ///< below this the sensor is implausible
  double foot_force_max_N = 3000.0;                 ///< above this the sensor is implausible
  double tilt_max_rad = 0.785;                      ///< torso tilt from upright that means a fall
  std::uint32_t max_consecutive_overruns = 3;       ///< this many overruns in a row trip
  int num_buses = 1;                                ///< buses watched for bus-off, <= kMaxBuses
  std::int64_t heartbeat_timeout_ns = 500'000'000;  ///< preflight: every node's heartbeat younger than this
  /// Sample plausibility (reject, do not act): a foot force stepping by more than this between
  /// samples (the robot's weight, 78 kg * g) is not physical.
  double foot_force_step_max_N = 765.2;
  /// A joint may move at most qd_max_radps * dt + this between samples (quantisation, jitter).
  double joint_jump_margin_rad = 0.01;
};

/// Everything the checks look at, gathered by the firmware each cycle.
struct SupervisorInputs {
  std::int64_t now_ns = 0;  ///< monotonic time of this cycle
  std::array<NodeHealth, kMaxNodes> nodes{};
  std::array<double, kNumJoints> q_rad{};                   ///< calibrated joint positions
  std::array<double, kNumJoints> qd_radps{};                ///< calibrated joint velocities
  std::array<double, kNumJoints> tau_meas_Nm{};             ///< measured joint torques
  std::array<double, kNumJoints> tau_cmd_Nm{};              ///< torques the controller wants to send
  std::array<double, 4> imu_quat_wxyz{1.0, 0.0, 0.0, 0.0};  ///< torso orientation, world <- torso
  std::array<double, 3> imu_gyro_radps{};                   ///< torso angular rate, torso frame
  std::array<double, 3> imu_acc_mps2{};                     ///< specific force, torso frame
  std::array<double, kNumFeet> foot_fz_N{};                 ///< foot normal forces
  std::uint32_t consecutive_overruns = 0;                   ///< overruns in a row up to this cycle
  std::uint32_t bus_off_mask = 0;                           ///< bit b set: bus b is bus-off
  bool estop = false;                                       ///< operator or hardware e-stop
  bool check_commands = true;     ///< false while no torque is commanded (boot, preflight)
  bool check_tilt = true;         ///< false before the robot stands (preflight on a crane)
  bool controller_fault = false;  ///< the mode's controller returned an error this cycle
};

/// A verdict: the first failed check, in a fixed priority order
/// (e-stop, bus-off, node fault, stale node, non-finite, out of range,
/// joint limit, torque limit, tilt, overruns, controller fault).
struct Verdict {
  Reason reason = Reason::kNone;
  std::uint8_t index = 0;  ///< node, bus, joint or channel, per Reason
  double value = 0.0;      ///< the offending value (age in s for kNodeStale)
  [[nodiscard]] constexpr bool tripped() const noexcept { return reason != Reason::kNone; }
};

/// Runs every check once. Pure; RT-safe; O(nodes + joints).
[[nodiscard]] Verdict check(const SupervisorLimits& limits, const SupervisorInputs& in) noexcept;

/// The first node whose data is past its hold deadline but within its stop bound
/// (kNodeStale, index = node, value = age in s): a fault that allows standing, answered
/// by a controlled stop. kNone when there is none. Pure; RT-safe; O(nodes).
[[nodiscard]] Verdict degraded(const SupervisorLimits& limits, const SupervisorInputs& in) noexcept;

/// The node's effective stale bound: the stop bound when it is graded, else its deadline.
[[nodiscard]] std::int64_t stale_bound_ns(const SupervisorLimits& limits, int node) noexcept;

/// Preflight (before torque enable): every node present with a heartbeat and fresh data, every
/// measurement finite and in range, the IMU quaternion normalised, and the
/// tables valid. Returns the first failure (kPreflight never appears: the
/// failing check's own reason is returned). Pure; RT-safe.
[[nodiscard]] Verdict preflight(const SupervisorLimits& limits, const SupervisorInputs& in,
                                Status tables_status) noexcept;

/// Validates a limits set (counts in range, deadlines positive, min < max).
[[nodiscard]] Status validate(const SupervisorLimits& limits) noexcept;

/// One joint drive sample, calibrated.
struct JointSample {
  double q_rad = 0.0;
  double qd_radps = 0.0;
  double tau_Nm = 0.0;
};

/// Whether a joint sample is physically possible `dt_s` after the last accepted one: finite,
/// and q within qd_max * dt (+ margin) of `prev`. (|qd| and |tau| beyond their limits are
/// the supervisor's checks: a trip, as a real fall shows them first.)
/// A sample that fails is rejected (held, counted) instead of being acted on. Pure; RT-safe.
[[nodiscard]] bool joint_sample_plausible(const SupervisorLimits& limits, int joint, const JointSample& prev,
                                          const JointSample& s, double dt_s) noexcept;
/// Whether a joint sample continues a rejected one (finite, q within one period's motion of it):
/// two consistent samples in a row are real, however implausible, and are passed to the checks.
[[nodiscard]] bool joint_sample_confirms(const SupervisorLimits& limits, int joint,
                                         const JointSample& pending, const JointSample& s,
                                         double dt_s) noexcept;
/// Whether an orientation quaternion is a rotation (finite, | |q| - 1 | <= quat_norm_tol).
[[nodiscard]] bool quat_plausible(const SupervisorLimits& limits,
                                  const std::array<double, 4>& q_wxyz) noexcept;
/// Whether a foot normal force is possible after `fz_prev_N`: finite, in range, and stepping
/// by at most foot_force_step_max_N.
[[nodiscard]] bool foot_sample_plausible(const SupervisorLimits& limits, double fz_prev_N,
                                         double fz_N) noexcept;
/// Whether a foot force continues a rejected one (finite, within a step of it).
[[nodiscard]] bool foot_sample_confirms(const SupervisorLimits& limits, double fz_pending_N,
                                        double fz_N) noexcept;
/// Whether an IMU rate / specific-force sample is finite and within the plausible ranges.
[[nodiscard]] bool imu_sample_plausible(const SupervisorLimits& limits,
                                        const std::array<double, 3>& gyro_radps,
                                        const std::array<double, 3>& acc_mps2) noexcept;

/// The latched trip: the first verdict that tripped, with when it happened.
struct Trip {
  Verdict verdict{};
  std::uint64_t cycle = 0;  ///< cycle counter at the trip
  std::int64_t t_ns = 0;    ///< monotonic time of the trip
};

/// Stateful wrapper: runs check() each cycle and latches the first trip until
/// reset(); runs degraded() and the held-fraction average and latches the first
/// controlled-stop cause until clear_stop() or reset(). RT-safe (no heap, no
/// system calls). update() may run more than once per cycle: the average
/// advances with now_ns only.
class Supervisor {
 public:
  Supervisor() = default;
  explicit Supervisor(const SupervisorLimits& limits) noexcept : limits_(limits) {}

  /// Runs the checks; returns the current verdict (the latched one once tripped).
  Verdict update(const SupervisorInputs& in, std::uint64_t cycle) noexcept;
  /// Latches a trip for a cause found outside check() (e.g. preflight). RT-safe.
  void trip(const Verdict& v, std::uint64_t cycle, std::int64_t t_ns) noexcept;
  /// Clears the latches and the averages (operator reset, off the fault path). RT-safe.
  void reset() noexcept;
  /// Clears the controlled-stop latch (walking resumed; a fault still there latches again). RT-safe.
  void clear_stop() noexcept {
    stop_latched_ = false;
    stop_ = Trip{};
  }

  [[nodiscard]] bool tripped() const noexcept { return latched_; }
  [[nodiscard]] const Trip& last_trip() const noexcept { return trip_; }
  /// A controlled stop into stand is asked for (a fault that allows standing).
  [[nodiscard]] bool stop_requested() const noexcept { return stop_latched_; }
  [[nodiscard]] const Trip& stop_cause() const noexcept { return stop_; }
  /// A node's held fraction (exponential average), for logs and tests.
  [[nodiscard]] double held_fraction(int node) const noexcept {
    return node >= 0 && node < kMaxNodes ? held_fraction_[node] : 0.0;
  }
  [[nodiscard]] const SupervisorLimits& limits() const noexcept { return limits_; }

 private:
  void track_held(const SupervisorInputs& in) noexcept;

  SupervisorLimits limits_{};
  bool latched_ = false;
  Trip trip_{};
  bool stop_latched_ = false;
  Trip stop_{};
  std::array<double, kMaxNodes> held_fraction_{};
  std::array<std::uint32_t, kMaxNodes> held_prev_{};
  std::int64_t held_t_ns_ = 0;
  bool held_started_ = false;
};

}  // namespace stride::core::supervisor
