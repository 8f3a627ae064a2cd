#pragma once
/// @file
/// The node side of the protocol (PROTOCOL.md sections 4-6), written once for every
/// emulation of the robot's nodes (simhost's nodes, the drivers' and the firmware's
/// test doubles): the NMT state a command leads to, and DriveNode, the protocol state of
/// one joint drive - its configuration, the command latched at each SYNC, the drive
/// state (the torque-enable handshake, damping, fault and e-stop latches) and the
/// command timeout. No physics: the caller turns torque_demand_Nm() into a torque and
/// sends the frames; where a transition has the drive report an EMCY, the call returns
/// it (sent after the transition: the EMCY carries the new drive state).
/// RT-safe: no heap, no I/O.

#include <cstdint>

#include "stride/drivers/protocol.h"

namespace stride::drivers {

/// The NMT state a node is in after command `c` (CiA 301). A reset passes through
/// boot-up (the node then sends its boot-up heartbeat) and ends pre-operational.
[[nodiscard]] proto::NmtState nmt_after(proto::NmtCommand c) noexcept;
/// True for the two reset commands (the node sends a boot-up heartbeat).
[[nodiscard]] constexpr bool nmt_is_reset(proto::NmtCommand c) noexcept {
  return c == proto::NmtCommand::kResetNode || c == proto::NmtCommand::kResetCommunication;
}

/// An EMCY a drive transition asks for (none when !send).
struct DriveEmcy {
  bool send = false;
  proto::EmcyCode code = proto::EmcyCode::kNoError;
  std::uint32_t detail = 0;
};

class DriveNode {
 public:
  DriveNode() = default;
  /// `defaults`: the configuration in force before the master sends one (and after a reset).
  explicit DriveNode(const proto::JointConfig& defaults) noexcept : defaults_(defaults), config_(defaults) {}

  /// JOINT_CONFIG: applied in any NMT state (the caller echoes it on JOINT_CONFIG_ACK).
  void on_config(const proto::JointConfig& c) noexcept {
    config_ = c;
    configured_ = true;
  }
  /// JOINT_CMD: kept until the next SYNC, which latches it if it carries that SYNC's counter.
  void on_command(const proto::JointCommand& c) noexcept {
    pending_ = c;
    have_pending_ = true;
  }
  /// E-stop frame: torque off, kEstop latched. Returns the EMCY (kEstopReceived) unless
  /// already latched.
  [[nodiscard]] DriveEmcy on_estop(std::uint8_t reason) noexcept;
  /// NMT command `c` received; `nmt_now` is the node's NMT state after it. Reset node
  /// restores the defaults (and clears the latches); outside operational the drive
  /// disables (fault and e-stop stay latched) and drops its pending command.
  void on_nmt(proto::NmtCommand c, proto::NmtState nmt_now) noexcept;
  /// SYNC `counter`: latches the command meant for it (only when `operational`) and
  /// advances the drive state; without a fresh command a drive in kTorque counts stale
  /// SYNCs and damps after the configured timeout.
  [[nodiscard]] DriveEmcy on_sync(std::uint8_t counter, bool operational) noexcept;
  /// An injected drive fault's window: opening it latches kFault (EMCY kValveFault,
  /// detail `joint`) unless in e-stop; while open the fault cannot be reset.
  [[nodiscard]] DriveEmcy set_fault(bool active, std::uint32_t joint) noexcept;
  /// No SYNC for the heartbeat timeout: a drive in kTorque damps (EMCY kHeartbeatLost, detail `joint`).
  [[nodiscard]] DriveEmcy on_sync_lost(std::uint32_t joint) noexcept;

  /// The torque the drive's state asks for, before any clip: the latched command in
  /// kTorque (held while stale), -kd_safe * qd in kDamping, else 0.
  [[nodiscard]] double torque_demand_Nm(double qd_radps) const noexcept;

  [[nodiscard]] proto::DriveState state() const noexcept { return state_; }
  [[nodiscard]] const proto::JointConfig& config() const noexcept { return config_; }
  [[nodiscard]] bool configured() const noexcept { return configured_; }
  /// The command in force (the last one latched).
  [[nodiscard]] const proto::JointCommand& latched() const noexcept { return latched_; }
  /// The last SYNC found no fresh command (JOINT_STATE flag kJsCmdStale).
  [[nodiscard]] bool cmd_stale() const noexcept { return cmd_stale_; }

 private:
  proto::JointConfig defaults_{};
  proto::JointConfig config_{};
  bool configured_ = false;
  proto::DriveState state_ = proto::DriveState::kDisabled;
  proto::JointCommand pending_{};
  proto::JointCommand latched_{};
  bool have_pending_ = false;
  int stale_ = 0;
  bool cmd_stale_ = false;
  bool fault_active_ = false;
  bool rejected_reported_ = false;
};

}  // namespace stride::drivers
