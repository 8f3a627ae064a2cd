#pragma once
/// @file
/// FaultyBus: a `CanBus` decorator that injects bus-level faults on the simulator's
/// side of any bus (in-process, virtual, SocketCAN), so that every run, including the
/// fastest in-process lockstep, can have them: frame loss at a rate; corruption as a CAN
/// controller sees it (flipped bits fail the CRC: an error frame and a retransmission,
/// so the frame is late by retransmit_s per failed try, and lost only after the retry
/// limit); corruption the CRC misses (one data bit flipped and delivered) at its own
/// explicit rate; a delivery delay; and bus-off of the simulator's endpoint for a while
/// (nothing in or out; status kBusOff). Delayed frames keep their order (a frame waits
/// behind a retransmitted one, as in a controller's queue).
/// Faults apply to frames in both directions (received from the master and sent by the
/// emulated nodes). The drivers' VirtualBus has its own wire-level fault model
/// (FaultConfig) as well; this one works on every bus.
///
/// Deterministic: every decision comes from a splitmix64 of (seed, direction, frame
/// sequence number), and time comes from a clock the owner supplies (simulated time in
/// lockstep, so a delay never deadlocks the lockstep). Not thread-safe. Not RT code.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>

#include "stride/drivers/can_bus.h"

namespace stride::simhost {

/// The bus faults active now (the scenario's fault scheduler updates them).
struct BusFaults {
  double loss_rate = 0.0;  ///< probability per frame, [0, 1]: lost on the wire
  /// Probability per transmission attempt that bits flip, [0, 1]: the receivers' CRC
  /// check fails, an error frame follows and the sender retransmits (CanLayer).
  double corrupt_rate = 0.0;
  double delay_s = 0.0;  ///< added to every frame's delivery
  bool bus_off = false;  ///< the endpoint is bus-off while set
  /// Probability per frame that flipped bits pass the CRC and reach the receiver, [0, 1].
  double undetected_rate = 0.0;
};

/// The CAN controller's side of corruption (plant.h CanPlant).
struct CanLayer {
  int retry_limit = 16;          ///< retransmissions before a frame is given up (lost)
  double retransmit_s = 150e-6;  ///< delay added per failed attempt (error frame + retransmission)
};

class FaultyBus final : public drivers::CanBus {
 public:
  /// `inner` must outlive this; `now_s` gives the current (simulated) time.
  FaultyBus(drivers::CanBus& inner, std::function<double()> now_s, std::uint64_t seed);

  void set_faults(const BusFaults& f);
  /// The CAN controllers' retransmission behaviour (plant.h CanPlant).
  void set_can_layer(const CanLayer& c) { can_ = c; }
  [[nodiscard]] const BusFaults& faults() const { return faults_; }

  drivers::IoResult read(std::span<drivers::CanFrame> out) noexcept override;
  drivers::IoResult write(std::span<const drivers::CanFrame> frames) noexcept override;
  drivers::BusStatus status() const noexcept override;
  drivers::BusCounters counters() const noexcept override;
  drivers::Status set_filters(std::span<const drivers::CanFilter> filters) noexcept override {
    return inner_.set_filters(filters);
  }
  void set_restart_policy(const drivers::RestartPolicy& p) noexcept override { inner_.set_restart_policy(p); }
  void poll_restart() noexcept override { inner_.poll_restart(); }
  drivers::Status restart() noexcept override { return inner_.restart(); }
  bool wait_readable(std::int64_t timeout_ns) noexcept override { return inner_.wait_readable(timeout_ns); }
  const char* name() const noexcept override { return inner_.name(); }

 private:
  /// Applies loss, CRC-detected corruption (retransmission delay, lost after the retry
  /// limit) and undetected corruption; returns false if the frame is lost.
  bool mangle(drivers::CanFrame& f, std::uint64_t dir, double* extra_delay_s);
  drivers::CanBus& inner_;
  std::function<double()> now_s_;
  std::uint64_t seed_;
  std::uint64_t seq_ = 0;
  BusFaults faults_{};
  CanLayer can_{};
  struct Held {
    double due_s;
    drivers::CanFrame frame;
  };
  std::deque<Held> rx_held_, tx_held_;
  drivers::BusCounters extra_{};
  std::uint64_t bus_off_events_ = 0;
};

}  // namespace stride::simhost
