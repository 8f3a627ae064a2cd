#pragma once
/// @file
/// The seam between the firmware cycle and the buses: RobotIo reads every bus
/// (bounded), decodes the frames into calibrated Measurements, and encodes and
/// writes the commands. CanRobotIo (can_robot_io.h) implements it over the
/// drivers' CanBus set; tests may implement it directly (a fake robot).
///
/// Lifecycle (ros2_control shape): configure() and activate()/deactivate() are
/// NOT RT-safe (they open sockets, size buffers); read() and write() are the
/// only calls made on the RT thread and must be RT-safe (no heap, no locks
/// shared with other threads, no system calls other than bus I/O).

#include <array>
#include <cstdint>

#include "stride/core/status.h"
#include "stride/core/supervisor/supervisor.h"

namespace stride::firmware {

/// What the robot measured, calibrated (q = sign * (raw - offset)), SI units.
/// Joint order: the core's actuator order (core/model/robot_indices.h).
struct Measurements {
  static constexpr int kJoints = stride::core::supervisor::kNumJoints;
  std::int64_t t_ns = 0;  ///< time of this read (cycle clock)
  std::array<double, kJoints> q_rad{};
  std::array<double, kJoints> qd_radps{};
  std::array<double, kJoints> tau_Nm{};                     ///< measured joint torques
  std::array<double, 4> imu_quat_wxyz{1.0, 0.0, 0.0, 0.0};  ///< world <- torso
  std::array<double, 3> imu_gyro_radps{};                   ///< torso frame
  std::array<double, 3> imu_acc_mps2{};                     ///< specific force, torso frame
  std::array<std::array<double, 3>, 2> foot_force_N{};      ///< per foot (0 left): fx, fy, fz, sensor frame
  std::array<stride::core::supervisor::NodeHealth, stride::core::supervisor::kMaxNodes> nodes{};
  std::uint32_t bus_off_mask = 0;    ///< bit b: bus b is bus-off
  bool hw_estop = false;             ///< a hardware e-stop seen on a bus
  std::uint32_t rx_frames = 0;       ///< frames read this cycle
  std::uint32_t rx_rejected = 0;     ///< malformed / unknown frames this cycle
  std::uint32_t rx_implausible = 0;  ///< decoded samples rejected as implausible this cycle (held)
};

/// What the cycle sends.
struct ActuatorCommands {
  std::array<double, stride::core::supervisor::kNumJoints> tau_Nm{};
  bool torque_enable = false;  ///< true: the drives apply tau_Nm (after the enable handshake)
  bool damping = false;        ///< with torque_enable false: the drives damp on their own (safe stop
                               ///< after the ramp); false: torque off (boot, preflight)
  bool estop = false;          ///< broadcast the protocol's e-stop frame this cycle
};

class RobotIo {
 public:
  virtual ~RobotIo() = default;
  /// Reads all pending frames on every bus (bounded per bus), decodes them and
  /// updates `m` in place (fields not refreshed keep their last value; node
  /// health says how old they are). RT-safe.
  virtual void read(std::int64_t now_ns, Measurements& m) noexcept = 0;
  /// Encodes and writes the commands (and the SYNC that makes them take
  /// effect, where the protocol wants one). RT-safe.
  virtual void write(std::int64_t now_ns, const ActuatorCommands& c) noexcept = 0;
  /// Lockstep only: blocks until the simulator has completed the step that the
  /// last write()'s SYNC asked for and its frames are readable, or until
  /// timeout_ns passes (returns false). RT-safe (bus I/O only). The default is
  /// for in-process use, where the caller steps the simulator itself.
  virtual bool wait_step(std::int64_t timeout_ns) noexcept {
    (void)timeout_ns;
    return true;
  }
};

}  // namespace stride::firmware
