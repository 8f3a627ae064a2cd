#pragma once
/// @file
/// Operator commands (start walking, stop, set v_des, e-stop, reset) and the
/// firmware's published status, shared between the RT thread and the non-RT
/// control-socket thread without locks: commands through an SpscRing, the
/// e-stop additionally through an atomic flag (so that a full queue can never
/// delay it), the status through a seqlock the RT thread writes wait-free.
///
/// Wire format on the control socket (one datagram per command, ASCII):
///   "start" | "stop" | "stand" | "reset" | "estop" | "vdes <m/s>" | "status"
/// The firmware answers each datagram with one line: "ok ..." or "error ...".

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace stride::firmware {

enum class CommandKind : std::uint8_t {
  kNone = 0,
  kStartWalking = 1,  ///< stand -> walk
  kStop = 2,          ///< walk -> stand
  kSetVdes = 3,       ///< value = m/s
  kEStop = 4,         ///< -> safe stop, latched
  kReset = 5,         ///< safe stop (after ramp) -> preflight again
  kStand = 6,         ///< preflight passed -> enable torque and stand (when auto_stand is off)
};

struct Command {
  CommandKind kind = CommandKind::kNone;
  double value = 0.0;
  std::uint64_t seq = 0;  ///< the control thread's counter (for the log)
};
static_assert(std::is_trivially_copyable_v<Command>);

/// The firmware's modes.
enum class Mode : std::uint8_t { kBoot = 0, kPreflight = 1, kStand = 2, kWalk = 3, kSafeStop = 4 };
[[nodiscard]] const char* to_string(Mode m) noexcept;

/// What the RT thread publishes each cycle for stride-ctl status and the log.
struct StatusSnapshot {
  std::uint64_t cycle = 0;
  std::int64_t t_ns = 0;
  Mode mode = Mode::kBoot;
  std::uint8_t trip_reason = 0;  ///< supervisor::Reason of the latched trip
  std::uint8_t trip_index = 0;
  double trip_value = 0.0;
  std::uint64_t trip_cycle = 0;
  double v_des_mps = 0.0;
  double safe_stop_scale = 1.0;  ///< torque ramp factor in safe stop (1 -> 0)
  std::uint64_t overruns = 0;
  std::uint64_t log_dropped = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t rx_rejected = 0;
  std::uint64_t rx_implausible = 0;  ///< samples rejected as physically impossible (held), since activation
  bool torque_enabled = false;
  bool degraded_rt = false;           ///< RT setup was not fully permitted
  std::uint8_t preflight_reason = 0;  ///< last preflight failure (supervisor::Reason)
  std::uint8_t preflight_index = 0;
};
static_assert(std::is_trivially_copyable_v<StatusSnapshot>);

/// Single-writer seqlock. write() is wait-free (RT thread); read() retries while
/// a write is in progress (non-RT thread). The payload is copied through
/// atomic words so there is no data race in the C++ memory model.
template <typename T>
class SeqLock {
  static_assert(std::is_trivially_copyable_v<T>);
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  void write(const T& v) noexcept {
    std::array<std::uint64_t, kWords> w{};
    std::memcpy(w.data(), &v, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(w[i], std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
  }
  T read() const noexcept {
    std::array<std::uint64_t, kWords> w{};
    for (;;) {
      const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 & 1) continue;
      for (std::size_t i = 0; i < kWords; ++i) w[i] = data_[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) break;
    }
    T v{};
    std::memcpy(static_cast<void*>(&v), w.data(), sizeof(T));
    return v;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> data_{};
};

/// Parses one control-socket datagram. Not RT (runs on the control thread);
/// no heap. Returns false and writes a reason when the text is not a command.
bool parse_command(const char* text, std::size_t len, Command& out, const char** why) noexcept;

}  // namespace stride::firmware
