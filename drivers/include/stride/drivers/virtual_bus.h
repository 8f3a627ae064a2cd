#pragma once
/// @file
/// VirtualBus: a user-space CAN bus shared by processes on one host, for
/// kernels without CAN (DESIGN.md sections 1 and 7). One bus is one POSIX
/// shared-memory segment (/dev/shm/stride-vbus-<name>) holding a process-shared
/// robust mutex, the queue of frames waiting for the bus, and the ring of
/// frames that went over it. Every endpoint (one per node controller) maps it.
///
/// Bit timing: a frame occupies the bus for its exact stuffed length
/// (frame_timing.h) at the configured bit rate; frames waiting when the bus
/// becomes free are arbitrated by identifier (lowest wins, as on CAN), so bus
/// load and arbitration delay are real. Timing::kRealTime delivers a frame when
/// CLOCK_MONOTONIC passes its end of transmission; Timing::kLogical serialises
/// frames on a modelled clock and delivers them at once (for lockstep runs that
/// go faster than real time) while still stamping modelled times; the modelled
/// clock advances with the frames on the bus, and for an endpoint that is
/// bus-off with the wire time of the frames its write() could not send.
///
/// Fault injection (FaultConfig, in the shared segment, so any process - e.g.
/// the simulator's fault scheduler - may change it during a run): loss rate,
/// corruption rate (one payload bit flipped, as a CRC escape would), extra
/// delay, and bus-off of one endpoint at a frame index for a duration. Faults
/// are drawn from a seeded generator indexed by the frame's sequence number,
/// so a run is reproducible.
///
/// RT safety: read(), write(), status(), counters(), poll_restart() take the
/// shared mutex (held for O(frames) work, never across a system call other
/// than an uncontended futex wake) and never allocate. open()/close() and
/// set_faults() are not RT-safe.

#include <cstdint>
#include <memory>
#include <string>

#include "stride/drivers/can_bus.h"

namespace stride::drivers {

/// Faults of one virtual bus. Rates are probabilities per frame in [0, 1].
struct FaultConfig {
  double loss_rate = 0.0;           ///< frame consumes bus time but reaches nobody (counted as lost)
  double corrupt_rate = 0.0;        ///< one data bit flipped in the delivered frame
  std::int64_t extra_delay_ns = 0;  ///< added to every delivery (>= 0)
  /// Bus-off of endpoint `bus_off_endpoint` (its name) when the bus's frame
  /// sequence number reaches `bus_off_at_frame` (0 = never), for `bus_off_ns`
  /// (then the endpoint may restart, per its RestartPolicy).
  std::uint64_t bus_off_at_frame = 0;
  std::int64_t bus_off_ns = 50000000;
  std::array<char, 16> bus_off_endpoint{};
  std::uint64_t seed = 1;  ///< fault generator seed
};

/// Parses "loss=0.01,corrupt=0.001,delay_us=200,busoff_at=1000,busoff_ms=50,busoff_node=can0.m,seed=7"
/// (any subset, any order). Returns false and sets *error on a bad spec. Not RT-safe.
bool parse_fault_spec(const std::string& spec, FaultConfig& out, std::string* error);

/// Configuration fixed when a bus segment is created.
struct VirtualBusConfig {
  enum class Timing : std::uint8_t { kRealTime = 0, kLogical = 1 };
  std::uint32_t bitrate_bps = 1000000;
  std::uint32_t data_bitrate_bps = 0;  ///< FD data phase (0 = nominal)
  bool fd = false;                     ///< FD frames allowed
  Timing timing = Timing::kRealTime;
  FaultConfig faults{};
};

/// One endpoint of a shared virtual bus.
class VirtualBus final : public CanBus {
 public:
  /// Creates the bus segment `bus_name` (replacing a stale one) and attaches an
  /// endpoint named `endpoint`. Not RT-safe. nullptr and *error on failure.
  static std::unique_ptr<VirtualBus> create(const std::string& bus_name, const VirtualBusConfig& cfg,
                                            const std::string& endpoint, std::string* error = nullptr);
  /// Attaches to an existing bus (waits up to `wait_ms` for its creator). Not RT-safe.
  static std::unique_ptr<VirtualBus> attach(const std::string& bus_name, const std::string& endpoint,
                                            std::string* error = nullptr, int wait_ms = 2000);
  /// Removes the named segment (processes already attached keep it). Not RT-safe.
  static void unlink(const std::string& bus_name);

  ~VirtualBus() override;

  IoResult read(std::span<CanFrame> out) noexcept override;
  IoResult write(std::span<const CanFrame> frames) noexcept override;
  BusStatus status() const noexcept override;
  BusCounters counters() const noexcept override;
  Status set_filters(std::span<const CanFilter> filters) noexcept override;
  void set_restart_policy(const RestartPolicy& policy) noexcept override;
  void poll_restart() noexcept override;
  Status restart() noexcept override;
  bool wait_readable(std::int64_t timeout_ns) noexcept override;
  const char* name() const noexcept override;

  /// Replaces the bus's fault configuration for every endpoint. Not RT-safe.
  void set_faults(const FaultConfig& faults) noexcept;
  /// The bus's whole-bus statistics: frames and bus time, ns, since creation.
  struct BusStats {
    std::uint64_t frames = 0;
    std::int64_t busy_ns = 0;           ///< sum of frame times
    std::int64_t max_arb_delay_ns = 0;  ///< longest wait from write() to start of transmission
    std::int64_t modelled_now_ns = 0;   ///< end of the last frame (logical timing)
  };
  [[nodiscard]] BusStats bus_stats() const noexcept;

  struct Impl;

 private:
  explicit VirtualBus(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace stride::drivers
