#pragma once
/// @file
/// `CanBus`: the one interface between the node drivers (firmware, simhost's
/// emulated nodes, test masters) and a CAN bus. Implementations:
///   - SocketCanBus  (socketcan_bus.h): Linux raw sockets, the robot and vcan;
///   - VirtualBus    (virtual_bus.h): user-space bus between processes on one
///     host, bit timing, arbitration and fault injection;
///   - InProcessBus  (inprocess_bus.h): endpoints of one hub in one process.
///
/// Contract of every implementation:
///   - read() and write() never block and never allocate; they are the only
///     calls meant for the real-time thread, together with status(),
///     counters() and poll_restart();
///   - a node does not receive its own frames (no local loopback);
///   - errors are reported through the returned IoResult, BusStatus and the
///     counters, never by exceptions or logging.
/// Not thread-safe: one thread uses one CanBus object (open one per thread).

#include <cstdint>
#include <span>

#include "stride/core/status.h"
#include "stride/drivers/can_frame.h"

namespace stride::drivers {

using core::Status;

/// Error state of the controller as CAN defines it (ISO 11898-1 fault confinement).
enum class BusState : std::uint8_t {
  kErrorActive = 0,  ///< normal
  kErrorWarning,     ///< an error counter >= 96
  kErrorPassive,     ///< an error counter >= 128
  kBusOff,           ///< TEC > 255: the node does not take part in bus traffic
  kDown,             ///< not opened / interface down
};

/// Name of a bus state (static storage). Real-time safe.
[[nodiscard]] const char* to_string(BusState s) noexcept;

/// What to do after bus-off. SocketCAN's own restart-ms defaults to 0 (never):
/// Stride always sets a policy explicitly (DESIGN.md section 7).
struct RestartPolicy {
  enum class Mode : std::uint8_t {
    kManual = 0,  ///< stay bus-off until restart() is called
    kAuto,        ///< restart after `delay_ms`, at most `max_restarts` times
  };
  Mode mode = Mode::kAuto;
  std::uint32_t delay_ms = 100;    ///< wait after bus-off before restarting
  std::uint32_t max_restarts = 3;  ///< then stay bus-off (latched fault); 0 = unlimited
};

/// Cumulative counters of a bus endpoint. Monotonic; never reset by the bus.
struct BusCounters {
  std::uint64_t rx_frames = 0;             ///< data frames delivered by read()
  std::uint64_t tx_frames = 0;             ///< frames accepted by write()
  std::uint64_t rx_overflow = 0;           ///< frames lost because the receive queue was full
                                           ///< (SocketCAN: SO_RXQ_OVFL; virtual bus: ring lap)
  std::uint64_t tx_dropped = 0;            ///< frames write() could not queue (queue full, bus-off)
  std::uint64_t rx_filtered = 0;           ///< frames dropped by user-space filters (virtual buses)
  std::uint64_t error_frames = 0;          ///< error frames / error events seen
  std::uint64_t bus_off_events = 0;        ///< transitions into kBusOff
  std::uint64_t error_passive_events = 0;  ///< transitions into kErrorPassive
  std::uint64_t restarts = 0;              ///< bus-off recoveries performed
  std::uint64_t rx_corrupted = 0;          ///< fault injection: frames delivered corrupted
  std::uint64_t lost = 0;                  ///< fault injection: frames lost on the wire
};

/// Instantaneous status of a bus endpoint.
struct BusStatus {
  BusState state = BusState::kDown;
  std::uint16_t tx_error_count = 0;  ///< TEC if known, else 0
  std::uint16_t rx_error_count = 0;  ///< REC if known, else 0
  bool fd_enabled = false;           ///< FD frames may be written
  bool restart_latched = false;      ///< bus-off and the restart policy gave up
};

/// Events raised by one read() or write() call (bit mask).
enum BusEvent : std::uint16_t {
  kEventNone = 0,
  kEventBusOff = 1u << 0,        ///< the bus went bus-off during this call
  kEventErrorPassive = 1u << 1,  ///< entered error-passive
  kEventRxOverflow = 1u << 2,    ///< rx_overflow grew
  kEventRestarted = 1u << 3,     ///< a bus-off restart completed
  kEventErrorFrame = 1u << 4,    ///< at least one error frame was seen
  kEventTxFull = 1u << 5,        ///< not every frame could be queued
};

/// Result of a batched read() or write().
struct IoResult {
  Status status = Status::kOk;        ///< kOk; kFault when bus-off / down; kInvalidArgument for a bad frame
  std::uint32_t count = 0;            ///< frames read, or frames accepted for transmission
  std::uint16_t events = kEventNone;  ///< BusEvent bits
};

/// A receive filter: a frame passes when (frame.id & mask) == (id & mask) and
/// its extended flag equals `extended`. An empty filter set passes every frame.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

/// Maximum number of filters any implementation accepts.
inline constexpr std::size_t kMaxFilters = 64;

/// The bus interface. See the file comment for the contract.
class CanBus {
 public:
  virtual ~CanBus() = default;
  CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  /// Reads up to out.size() received data frames, oldest first, without
  /// blocking. Error frames update status() and counters() and are not
  /// returned. RT-safe.
  [[nodiscard]] virtual IoResult read(std::span<CanFrame> out) noexcept = 0;

  /// Queues frames for transmission in order, without blocking. Returns how
  /// many were accepted (a prefix of `frames`); the rest count as tx_dropped.
  /// Frames must be valid (valid_len(), 11-bit id unless extended, FD only if
  /// status().fd_enabled): an invalid frame stops the batch with
  /// kInvalidArgument. Bus-off: kFault, count 0. RT-safe.
  [[nodiscard]] virtual IoResult write(std::span<const CanFrame> frames) noexcept = 0;

  /// Current status. RT-safe.
  [[nodiscard]] virtual BusStatus status() const noexcept = 0;

  /// Cumulative counters. RT-safe.
  [[nodiscard]] virtual BusCounters counters() const noexcept = 0;

  /// Installs receive filters (kernel filters for SocketCAN), replacing the
  /// previous set; at most kMaxFilters. Not RT-safe (call while configuring).
  [[nodiscard]] virtual Status set_filters(std::span<const CanFilter> filters) noexcept = 0;

  /// Sets the bus-off restart policy. Not RT-safe.
  virtual void set_restart_policy(const RestartPolicy& policy) noexcept = 0;

  /// Applies the restart policy: if bus-off and the policy's delay has passed,
  /// restarts. Called by read() too; callable alone. RT-safe (non-blocking).
  virtual void poll_restart() noexcept = 0;

  /// Requests a bus-off restart now, regardless of the policy (the operator's
  /// "manual restart"); clears a latched policy. Not RT-safe.
  [[nodiscard]] virtual Status restart() noexcept = 0;

  /// Blocks until a frame may be readable or `timeout_ns` passed (ns, >= 0).
  /// For non-RT processes (simulator, tests, tools); returns false on timeout.
  /// Not RT-safe.
  virtual bool wait_readable(std::int64_t timeout_ns) noexcept = 0;

  /// A short name for logs ("can0", "vbus:can1", ...), static for the object's life.
  [[nodiscard]] virtual const char* name() const noexcept = 0;
};

}  // namespace stride::drivers
