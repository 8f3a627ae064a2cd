#pragma once
/// @file
/// FirmwareCycle: one control period of the deployed program, as a function
/// over preallocated state. Each cycle():
///   1. reads every bus (bounded) and decodes (RobotIo::read);
///   2. takes operator commands (SPSC queue + the e-stop atomic, bounded);
///   3. estimates (inside the mode's controller, from the core);
///   4. supervises the measurements, runs the mode's controller, supervises
///      its command; a trip switches to safe stop in this same cycle, so the
///      torques written this cycle are already the safe-stop torques;
///   5. clamps, encodes and writes (RobotIo::write);
///   6. publishes the status (seqlock) and pushes a log record (SPSC ring).
/// No heap, no lock shared with a non-RT thread, no system call besides what
/// RobotIo does for bus I/O. The loop around it (real-time or lockstep) is in
/// rt.h.
///
/// Modes: boot -> preflight -> stand <-> walk; any -> safe stop (latched until
/// "reset", which returns to preflight once the ramp is over).
///
/// Lifecycle: configure() (not RT), activate() (not RT), cycle() (RT),
/// deactivate() (RT-safe: writes one torque-off command), error() (RT-safe).

#include <atomic>
#include <cstdint>

#include "stride/core/status.h"
#include "stride/core/supervisor/supervisor.h"
#include "stride/firmware/commands.h"
#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/log.h"
#include "stride/firmware/robot_io.h"
#include "stride/firmware/spsc_ring.h"

namespace stride::firmware {

/// What the loop tells the cycle about its own timing.
struct CycleTiming {
  std::uint32_t consecutive_overruns = 0;  ///< overruns in a row up to the previous cycle
  std::uint64_t overruns = 0;              ///< total
  std::int32_t wake_latency_ns = 0;        ///< this cycle's wake-up latency
  std::int32_t last_compute_ns = 0;        ///< previous cycle's compute time
  bool degraded_rt = false;                ///< RT setup was not fully permitted
};

/// Everything the cycle talks to; owned by the caller, outliving the cycle.
struct CycleResources {
  RobotIo* io = nullptr;                                                 ///< required
  ModeController* stand = nullptr;                                       ///< required
  ModeController* walk = nullptr;                                        ///< nullptr: "start" is refused
  SpscRing<Command>* commands = nullptr;                                 ///< optional operator command queue
  std::atomic<bool>* estop = nullptr;                                    ///< optional operator e-stop flag
  SeqLock<StatusSnapshot>* status = nullptr;                             ///< optional status publication
  Logger* log = nullptr;                                                 ///< optional
  stride::core::Status tables_status = stride::core::Status::kNotReady;  ///< from the table loader
  std::uint32_t log_every = 1;  ///< a cycle record every N cycles (events always)
};

class FirmwareCycle {
 public:
  FirmwareCycle() = default;

  /// Takes the configuration and the resources. Not RT-safe (may allocate, once).
  [[nodiscard]] stride::core::Status configure(const FirmwareConfig& cfg, const CycleResources& res);
  /// Resets every state to boot at time now_ns. Not RT-safe (call before the loop).
  [[nodiscard]] stride::core::Status activate(std::int64_t now_ns) noexcept;
  /// One control period at time now_ns (the loop's wake-up time). RT-safe.
  void cycle(std::int64_t now_ns, const CycleTiming& timing) noexcept;
  /// Before the cycle at `next_ns`: the active controller (stand or walk) warms
  /// its caches on the last measurements (ModeController::warm); nothing else
  /// happens, nothing is read or sent. RT-safe.
  void warm(std::int64_t next_ns) noexcept;
  /// Writes a torque-off command. RT-safe.
  void deactivate(std::int64_t now_ns) noexcept;
  /// Forces safe stop with the given reason (e.g. the loop's own failure). RT-safe.
  void error(stride::core::supervisor::Reason why, std::int64_t now_ns) noexcept;

  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  [[nodiscard]] const stride::core::supervisor::Supervisor& supervisor() const noexcept { return sup_; }
  [[nodiscard]] const ActuatorCommands& last_commands() const noexcept { return cmd_; }
  [[nodiscard]] const Measurements& measurements() const noexcept { return m_; }
  [[nodiscard]] const StatusSnapshot& status() const noexcept { return snap_; }
  [[nodiscard]] double v_des_mps() const noexcept { return v_des_mps_; }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycle_; }
  [[nodiscard]] stride::core::supervisor::Verdict last_preflight() const noexcept { return preflight_; }
  /// Torque commands clamped to tau_cmd_max_Nm so far.
  [[nodiscard]] std::uint64_t saturations() const noexcept { return saturations_; }

 private:
  void handle_commands(std::int64_t now_ns) noexcept;
  void handle(const Command& c, std::int64_t now_ns) noexcept;
  void enter(Mode m, std::int64_t now_ns) noexcept;
  void fill_supervisor_inputs(std::int64_t now_ns, const CycleTiming& timing) noexcept;
  void trip(const stride::core::supervisor::Verdict& v, std::int64_t now_ns) noexcept;
  void event(LogKind k, std::uint8_t a, std::uint8_t b, float value, std::int64_t now_ns) noexcept;
  ControlContext context(std::int64_t now_ns) const noexcept;

  const FirmwareConfig* cfg_ = nullptr;
  CycleResources res_{};
  SafeStopController safe_{};
  ZeroTorqueController zero_{};
  stride::core::supervisor::Supervisor sup_{};
  stride::core::supervisor::SupervisorInputs sin_{};
  stride::core::supervisor::Verdict preflight_{};
  Measurements m_{};
  ActuatorCommands cmd_{};
  Torques tau_{};
  StatusSnapshot snap_{};
  Mode mode_ = Mode::kBoot;
  ModeController* ctrl_ = nullptr;
  std::uint64_t cycle_ = 0;
  std::int64_t t_mode_ns_ = 0;
  std::int64_t t_preflight_ok_ns_ = -1;  ///< since when preflight passes continuously
  bool preflight_timeout_logged_ = false;
  bool stand_requested_ = false;
  bool stop_requested_ = false;  ///< walk -> stand asked for, waiting for the walk controller's stopped()
  bool estop_latched_ = false;
  double v_des_mps_ = 0.0;
  std::int64_t last_now_ns_ = 0;
  std::uint64_t saturations_ = 0;
  std::uint64_t overruns_logged_ = 0;
  std::uint64_t rx_frames_ = 0;
  std::uint64_t rx_rejected_ = 0;
  std::uint64_t rx_implausible_ = 0;
  CycleTiming timing_{};
};

}  // namespace stride::firmware
