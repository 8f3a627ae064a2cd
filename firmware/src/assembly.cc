#include "stride/firmware/assembly.h"

#include <utility>

namespace stride::firmware {

using stride::core::Status;

const char* to_string(StandKind k) noexcept {
  switch (k) {
    case StandKind::kPolicy:
      return "policy";
    case StandKind::kCorePd:
      return "core-pd";
    case StandKind::kPosture:
      return "posture";
  }
  return "?";
}

const CoreTables& FirmwareStack::shared_tables() {
  static const std::unique_ptr<CoreTables> t = [] {
    auto c = std::make_unique<CoreTables>();
    load_core_tables(*c);
    return c;
  }();
  return *t;
}

Status FirmwareStack::refuse(Status s, std::string what) {
  error_ = std::move(what);
  return s;
}

Status FirmwareStack::configure(const FirmwareConfig& cfg, std::span<stride::drivers::CanBus* const> buses,
                                const StackOptions& options) {
  if (tables_ != nullptr) return refuse(Status::kInvalidArgument, "the firmware stack is configured already");
  cfg_ = cfg;
  options_ = options;
  error_.clear();
  if (buses.size() != cfg_.buses.size())
    return refuse(Status::kInvalidArgument, "the configuration has " + std::to_string(cfg_.buses.size()) +
                                                " buses, " + std::to_string(buses.size()) + " were given");

  // The tables: every embedded blob validated, the standing controller and the coordinator built.
  if (options_.tables != nullptr) {
    tables_ = options_.tables;
  } else {
    owned_tables_ = std::make_unique<CoreTables>();
    load_core_tables(*owned_tables_, options_.coordinator.value_or(cfg_.coordinator), cfg_.standing);
    tables_ = owned_tables_.get();
  }
  if (tables_->check.status != Status::kOk)
    return refuse(tables_->check.status, "policy tables refused: " + tables_->check.note);
  if (!tables_->walking_ready) return refuse(Status::kNotReady, "policy tables: " + tables_->check.note);

  // The robot I/O over the buses.
  if (io_.configure(cfg_, buses) != Status::kOk)
    return refuse(Status::kInvalidArgument, "the node map does not match the CAN protocol's node ids");
  RobotIo* io = options_.wrap_io ? options_.wrap_io(io_) : &io_;
  if (io == nullptr) return refuse(Status::kInvalidArgument, "the robot I/O decorator returned none");

  // The mode controllers (the walk decorator may use the robot I/O decorator).
  core_stand_ = std::make_unique<CoreStandController>(
      options_.stand == StandKind::kPolicy ? &tables_->standing_ctrl : nullptr, cfg_.estimator,
      cfg_.lowlevel);
  posture_ = std::make_unique<PostureHoldAdapter>(cfg_, "stand: posture-hold ADAPTER (joint PD, no balance)");
  stand_ = options_.stand == StandKind::kPosture ? static_cast<ModeController*>(posture_.get())
                                                 : static_cast<ModeController*>(core_stand_.get());
  walk_ =
      std::make_unique<CoreWalkController>(&tables_->coordinator, cfg_.walk, cfg_.estimator, cfg_.lowlevel);
  walk_in_cycle_ = options_.wrap_walk ? options_.wrap_walk(*walk_) : walk_.get();
  if (walk_in_cycle_ == nullptr)
    return refuse(Status::kInvalidArgument, "the walk decorator returned no controller");

  CycleResources res;
  res.io = io;
  res.stand = stand_;
  res.walk = walk_in_cycle_;
  res.commands = &commands_;
  res.estop = &estop_;
  res.status = &status_;
  res.log = options_.log;
  res.tables_status = tables_->check.status;
  const Status c = cycle_.configure(cfg_, res);
  if (c != Status::kOk)
    return refuse(c, std::string("the cycle refused its configuration: ") + stride::core::to_string(c));
  configured_ = true;
  return Status::kOk;
}

Status FirmwareStack::activate(std::int64_t now_ns) {
  if (!configured_) return refuse(Status::kNotReady, "activate() before a successful configure()");
  const Status io = io_.activate();
  const Status c = cycle_.activate(now_ns);
  if (io != Status::kOk) return refuse(io, "NMT start or a joint configuration was not sent on every bus");
  if (c != Status::kOk)
    return refuse(c, std::string("the cycle did not activate: ") + stride::core::to_string(c));
  return Status::kOk;
}

bool FirmwareStack::command(CommandKind kind, double value) noexcept {
  Command c;
  c.kind = kind;
  c.value = value;
  c.seq = ++command_seq_;
  return commands_.push(c);
}

}  // namespace stride::firmware
