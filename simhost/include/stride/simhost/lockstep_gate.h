#pragma once
/// @file
/// LockstepGate: makes a lockstep simulator process deterministic over buses that
/// deliver independently (the user-space virtual bus between processes, SocketCAN).
///
/// Each bus is wrapped in a GateBus that holds back everything it receives until
/// the gate releases a whole cycle: the frames up to and including the next SYNC,
/// on every bus at once. The simulator then reads the buses in their fixed order
/// (0, 1, ...), so the order in which it handles frames (and logs them), and what
/// every node samples and answers, never depends on which bus's SYNC arrived first
/// or on how the master's writes were interleaved with the simulator's reads.
///
/// Usage (one cycle): pump() until cycle_ready() (every bus holds a SYNC), then
/// release_cycle(), read/poll the GateBuses, integrate the period. master_stopped()
/// tells a master that ended (an NMT stop to all nodes on every bus and no SYNC
/// after it). The same pattern is the drivers' lockstep test simulator's
/// (tests/drivers/can_lockstep.cc).
///
/// The gate sits directly on the raw buses (below simhost's FaultyBus), so scenario
/// bus faults act on released frames and a SYNC lost by a FaultyBus is never waited
/// for. A SYNC lost on the raw bus itself (drivers' VirtualBus fault injection) is
/// waited for until the next SYNC on that bus: releases then pair SYNC k on one bus
/// with SYNC k+1 on another; lockstep determinism assumes raw buses that deliver.
/// Not RT code.

#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <vector>

#include "stride/drivers/can_bus.h"

namespace stride::simhost {

/// One gated bus: reads return only released frames; writes pass through.
class GateBus final : public drivers::CanBus {
 public:
  /// `inner` is the raw bus (non-owning; must outlive this).
  explicit GateBus(drivers::CanBus& inner) : inner_(inner) {}

  /// Moves everything the raw bus has received into the hold queue.
  void pump();
  /// True when the hold queue contains a SYNC.
  [[nodiscard]] bool holds_sync() const { return syncs_held_ > 0; }
  /// True when the hold queue holds an NMT stop (or reset) to all nodes and no SYNC.
  [[nodiscard]] bool holds_master_stop() const;
  /// Lets reads pass the frames up to and including the first held SYNC.
  void release_cycle() { release_ = held_.empty() ? 0 : count_to_sync(); }
  /// Lets reads pass everything held.
  void release_all() { release_ = held_.size(); }
  /// Frames held (not yet released and read).
  [[nodiscard]] std::size_t held() const { return held_.size(); }

  drivers::IoResult read(std::span<drivers::CanFrame> out) noexcept override;
  drivers::IoResult write(std::span<const drivers::CanFrame> frames) noexcept override {
    return inner_.write(frames);
  }
  drivers::BusStatus status() const noexcept override { return inner_.status(); }
  drivers::BusCounters counters() const noexcept override { return inner_.counters(); }
  drivers::Status set_filters(std::span<const drivers::CanFilter> f) noexcept override {
    return inner_.set_filters(f);
  }
  void set_restart_policy(const drivers::RestartPolicy& p) noexcept override { inner_.set_restart_policy(p); }
  void poll_restart() noexcept override { inner_.poll_restart(); }
  drivers::Status restart() noexcept override { return inner_.restart(); }
  /// True at once when released frames are waiting; otherwise waits on the raw bus.
  bool wait_readable(std::int64_t timeout_ns) noexcept override {
    return release_ > 0 || inner_.wait_readable(timeout_ns);
  }
  const char* name() const noexcept override { return inner_.name(); }

 private:
  [[nodiscard]] std::size_t count_to_sync() const;
  drivers::CanBus& inner_;
  std::deque<drivers::CanFrame> held_;
  std::size_t release_ = 0;  ///< frames at the front of held_ that reads may return
  int syncs_held_ = 0;
};

/// The gates of all buses of one simulator.
class LockstepGate {
 public:
  /// Wraps each raw bus (non-owning; must outlive this).
  explicit LockstepGate(std::span<drivers::CanBus* const> raw_buses);

  /// The gated buses, in bus order (give these to SimSession / NodeEmulator).
  [[nodiscard]] std::span<drivers::CanBus* const> buses() const { return ptrs_; }
  /// Waits (bounded by timeout_ns) until some raw bus is readable, then pumps every bus.
  /// Returns true if any bus was readable.
  bool wait_and_pump(std::int64_t timeout_ns);
  /// Every bus holds a SYNC: the next cycle is complete.
  [[nodiscard]] bool cycle_ready() const;
  /// Every bus holds an NMT stop/reset to all nodes and no SYNC: the master ended.
  [[nodiscard]] bool master_stopped() const;
  void release_cycle();
  void release_all();

 private:
  std::vector<std::unique_ptr<GateBus>> gates_;
  std::vector<drivers::CanBus*> raw_;
  std::vector<drivers::CanBus*> ptrs_;
};

}  // namespace stride::simhost
