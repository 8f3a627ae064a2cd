#pragma once
/// @file
/// FirmwareStack: the firmware assembled once, from a configuration and the
/// buses to the cycle, for every program that runs it (stride-firmware,
/// stride-jitter, the experiment runner, the tests and the benches):
///   configuration -> buses -> tables (load_core_tables: validated, the
///   standing controller and the coordinator built) -> stand and walk
///   controllers -> CanRobotIo -> command queue, e-stop, status -> CycleResources
///   -> FirmwareCycle::configure; activate() then sends the nodes their
///   configuration and NMT start and resets the cycle to boot.
/// What differs between the programs is an option: the stand controller, the
/// coordinator's configuration, decorators around the walk controller and the
/// robot I/O (recorders, timers), the log sink.
///
/// configure() and activate() are not RT-safe and throw nothing: a refusal is a
/// Status with error() saying what. After them, cycle() runs as FirmwareCycle
/// says (RT-safe). The stack owns everything but the buses, the decorators and
/// the log sink, which must outlive it. Not movable (the cycle points into it).
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "stride/core/policy/coordinator.h"
#include "stride/core/status.h"
#include "stride/drivers/can_bus.h"
#include "stride/firmware/can_robot_io.h"
#include "stride/firmware/commands.h"
#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/core_stand.h"
#include "stride/firmware/core_tables.h"
#include "stride/firmware/core_walk.h"
#include "stride/firmware/cycle.h"
#include "stride/firmware/log.h"
#include "stride/firmware/spsc_ring.h"

namespace stride::firmware {

/// Which controller stand mode runs.
enum class StandKind {
  kPolicy,   ///< CoreStandController over the two 2-D standing policies (embedded tables)
  kCorePd,   ///< CoreStandController with its CoM-PD adapter instead of the policies
  kPosture,  ///< PostureHoldAdapter (joint PD, no balance)
};

/// "policy", "core-pd", "posture".
const char* to_string(StandKind k) noexcept;

struct StackOptions {
  StandKind stand = StandKind::kPolicy;
  /// Walk mode's coordinator; unset: the configuration's ("coordinator").
  std::optional<stride::core::policy::CoordinatorConfig> coordinator{};
  /// Optional: tables loaded already (load_core_tables), shared by several stacks
  /// (tests); they must outlive the stack, and `coordinator` is then not used.
  const CoreTables* tables = nullptr;
  /// Optional: given walk mode's controller, returns the one the cycle runs (a
  /// decorator around it, e.g. a recorder or a timer; it must outlive the stack).
  std::function<ModeController*(ModeController&)> wrap_walk{};
  /// Optional: given the CAN robot I/O, returns the RobotIo the cycle uses.
  std::function<RobotIo*(RobotIo&)> wrap_io{};
  Logger* log = nullptr;  ///< optional log sink (started by the caller)
};

class FirmwareStack {
 public:
  FirmwareStack() = default;
  FirmwareStack(const FirmwareStack&) = delete;
  FirmwareStack& operator=(const FirmwareStack&) = delete;

  /// Builds and configures everything over `buses` (`buses[b]` serves cfg.buses[b];
  /// non-owning). kOk, or the first refusal with error() saying what: the tables
  /// refused or incomplete, the node map against the protocol, the cycle's
  /// configuration. Call once. Not RT-safe.
  [[nodiscard]] stride::core::Status configure(const FirmwareConfig& cfg,
                                               std::span<stride::drivers::CanBus* const> buses,
                                               const StackOptions& options = {});
  /// Sends every drive its joint configuration and NMT start, then resets the
  /// cycle to boot at now_ns. The cycle is reset even when a bus refused a frame;
  /// that refusal is what is returned (error() says so). Not RT-safe.
  [[nodiscard]] stride::core::Status activate(std::int64_t now_ns);

  /// What the last refusal was ("" when none).
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

  [[nodiscard]] const FirmwareConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] FirmwareCycle& cycle() noexcept { return cycle_; }
  [[nodiscard]] const FirmwareCycle& cycle() const noexcept { return cycle_; }
  [[nodiscard]] CanRobotIo& io() noexcept { return io_; }
  [[nodiscard]] const CoreTables& tables() const noexcept { return *tables_; }
  /// Loads, validates and builds the embedded tables once per process (default
  /// CoordinatorConfig), for stacks that share them (StackOptions::tables). Not RT-safe.
  static const CoreTables& shared_tables();
  /// Stand mode's controller.
  [[nodiscard]] ModeController& stand() noexcept { return *stand_; }
  /// The core stand controller, or nullptr with StandKind::kPosture.
  [[nodiscard]] const CoreStandController* core_stand() const noexcept {
    return options_.stand == StandKind::kPosture ? nullptr : core_stand_.get();
  }
  /// Walk mode's controller (undecorated).
  [[nodiscard]] CoreWalkController& walk() noexcept { return *walk_; }
  [[nodiscard]] const CoreWalkController& walk() const noexcept { return *walk_; }
  /// What the cycle runs in walk mode (the decorator, if any).
  [[nodiscard]] ModeController& walk_in_cycle() noexcept { return *walk_in_cycle_; }
  [[nodiscard]] SpscRing<Command>& commands() noexcept { return commands_; }
  [[nodiscard]] std::atomic<bool>& estop() noexcept { return estop_; }
  [[nodiscard]] SeqLock<StatusSnapshot>& status() noexcept { return status_; }
  /// Queues one operator command (what the control socket does). False when the queue is full.
  bool command(CommandKind kind, double value = 0.0) noexcept;

 private:
  stride::core::Status refuse(stride::core::Status s, std::string what);

  FirmwareConfig cfg_{};
  StackOptions options_{};
  std::string error_;
  std::unique_ptr<CoreTables> owned_tables_;
  const CoreTables* tables_ = nullptr;
  std::unique_ptr<CoreStandController> core_stand_;
  std::unique_ptr<PostureHoldAdapter> posture_;
  std::unique_ptr<CoreWalkController> walk_;
  ModeController* stand_ = nullptr;
  ModeController* walk_in_cycle_ = nullptr;
  CanRobotIo io_;
  SpscRing<Command> commands_{64};
  std::atomic<bool> estop_{false};
  SeqLock<StatusSnapshot> status_;
  std::uint64_t command_seq_ = 0;
  bool configured_ = false;
  FirmwareCycle cycle_;
};

}  // namespace stride::firmware
