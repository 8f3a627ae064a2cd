#pragma once
/// @file
/// The mode controllers behind one small interface, so the cycle does not care
/// which core module computes the torques. The real controllers wrap the core's
/// coordinator + low level (walk, core_walk.h) and the standing-balance policies
/// + low level (stand, core_stand.h); an adapter (PostureHoldAdapter) says so in
/// its name() and is_adapter().
///
/// All methods are RT-safe: no heap, no system calls.

#include <array>
#include <cstdint>

#include "stride/core/status.h"
#include "stride/firmware/config.h"
#include "stride/firmware/robot_io.h"

namespace stride::firmware {

using Torques = std::array<double, kNumJoints>;

/// Inputs of one controller step.
struct ControlContext {
  const Measurements* m = nullptr;
  std::int64_t t_ns = 0;
  double dt_s = 0.0;
  double v_des_mps = 0.0;
};

class ModeController {
 public:
  virtual ~ModeController() = default;
  /// What this controller is, for logs and the status ("...adapter" for an adapter).
  [[nodiscard]] virtual const char* name() const noexcept = 0;
  /// True when this is an adapter (a stand-in), not the real controller.
  [[nodiscard]] virtual bool is_adapter() const noexcept = 0;
  /// Called on the cycle that enters the mode. RT-safe.
  virtual void enter(const ControlContext& ctx, const Torques& tau_last) noexcept = 0;
  /// One step: writes 12 torques. A non-kOk status is a controller fault. RT-safe.
  [[nodiscard]] virtual stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept = 0;
  /// The operator asked to stop (walk -> stand). A controller that needs to
  /// finish something first (the walk controller: slow down and end in double
  /// support) starts doing so; the cycle switches mode once stopped(). RT-safe.
  virtual void request_stop() noexcept {}
  /// True when a requested stop is complete (default: at once). RT-safe.
  [[nodiscard]] virtual bool stopped() const noexcept { return true; }
  /// Brings what the next step() reads into the caches without changing this
  /// controller's state or output (e.g. a dry step on a copy); `next` is the next
  /// cycle's context with the last measurements. Called by the real-time loop
  /// RtConfig::warm_lead_us before each period (default: nothing). RT-safe.
  virtual void warm(const ControlContext& next) noexcept { (void)next; }
};

/// Safe stop (real, not an adapter): joint damping tau = -kd qd plus the torque
/// of the cycle that tripped, both scaled by a ramp from 1 to 0 over ramp_s;
/// data from a stale joint node gives it no damping term (its qd cannot be
/// trusted). After the ramp the output is zero and done() is true: the cycle
/// then disables torque.
class SafeStopController final : public ModeController {
 public:
  SafeStopController() = default;
  /// Takes the gains, ramp time and node map. Not RT (call from configure).
  void configure(const FirmwareConfig& cfg) noexcept;
  const char* name() const noexcept override { return "safe-stop (damped ramp-down)"; }
  bool is_adapter() const noexcept override { return false; }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override;
  stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override;
  [[nodiscard]] double scale() const noexcept { return scale_; }
  [[nodiscard]] bool done() const noexcept { return scale_ <= 0.0; }

 private:
  std::array<double, kNumJoints> kd_{};
  std::array<int, kNumJoints> node_of_joint_{};
  std::array<std::int64_t, kNumJoints> deadline_ns_{};
  double ramp_s_ = 0.5;
  Torques tau_trip_{};
  std::int64_t t_enter_ns_ = 0;
  double scale_ = 1.0;
};

/// An adapter for stand mode (StandKind::kPosture, `--stand posture`): joint-space
/// PD that holds the posture the robot had when the mode was entered (kp, kd per
/// joint from the configuration). It does not balance: for bring-up and comparison
/// with the real stand controller.
class PostureHoldAdapter final : public ModeController {
 public:
  PostureHoldAdapter(const FirmwareConfig& cfg, const char* name) noexcept;
  const char* name() const noexcept override { return name_; }
  bool is_adapter() const noexcept override { return true; }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override;
  stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override;

 private:
  const char* name_;
  std::array<double, kNumJoints> kp_{};
  std::array<double, kNumJoints> kd_{};
  std::array<double, kNumJoints> q_hold_{};
};

/// Torque-off controller for boot and preflight: zero torques, enable false.
class ZeroTorqueController final : public ModeController {
 public:
  const char* name() const noexcept override { return "zero torque"; }
  bool is_adapter() const noexcept override { return false; }
  void enter(const ControlContext&, const Torques&) noexcept override {}
  stride::core::Status step(const ControlContext&, Torques& tau_out) noexcept override {
    tau_out.fill(0.0);
    return stride::core::Status::kOk;
  }
};

}  // namespace stride::firmware
