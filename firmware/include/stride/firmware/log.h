#pragma once
/// @file
/// Logging off the RT thread: the RT thread pushes fixed-size LogRecords into
/// an SpscRing (never blocks; a full ring drops the record and counts it); a
/// writer thread drains the ring and writes text lines to the log file.
///
/// Log file format (one record per line, space-separated, '#' lines are comments):
///   C <cycle> <t_s> <mode> <wake_latency_us> <compute_us> <v_des> <scale> <q x12> <qd x12> <tau_cmd x12>
///   E <cycle> <t_s> <event> <a> <b> <value>           (events: mode, trip, command, preflight, overrun)
/// and, at the end, "# dropped <n> written <n>".

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "stride/firmware/spsc_ring.h"

namespace stride::firmware {

enum class LogKind : std::uint8_t {
  kCycle = 0,
  kMode = 1,
  kTrip = 2,
  kCommand = 3,
  kPreflight = 4,
  kOverrun = 5,
  kControlledStop = 6
};

struct LogRecord {
  LogKind kind = LogKind::kCycle;
  std::uint8_t a = 0;  ///< mode / reason / command kind
  std::uint8_t b = 0;  ///< index
  std::uint8_t mode = 0;
  std::int32_t wake_latency_ns = 0;
  std::uint64_t cycle = 0;
  std::int64_t t_ns = 0;
  std::int32_t compute_ns = 0;
  float v_des_mps = 0.0f;
  float scale = 0.0f;
  float value = 0.0f;
  std::array<float, 12> q_rad{};
  std::array<float, 12> qd_radps{};
  std::array<float, 12> tau_cmd_Nm{};
};
static_assert(std::is_trivially_copyable_v<LogRecord>);

/// The writer thread and its ring.
class Logger {
 public:
  /// Allocates the ring (capacity a power of two). Not RT-safe.
  explicit Logger(std::size_t capacity) : ring_(capacity) {}
  ~Logger() { stop(); }
  Logger(const Logger&) = delete;
  Logger& operator=(const Logger&) = delete;

  /// Opens the file (empty path: records are drained and discarded) and starts
  /// the writer thread. Not RT-safe. Returns false with errno-text in `err`.
  bool start(const std::string& path, std::string& err);
  /// Drains what is left, writes the trailer, joins the thread. Not RT-safe.
  void stop();

  /// RT-safe, wait-free: false when the ring was full (the record is counted as dropped).
  bool log(const LogRecord& r) noexcept { return ring_.push(r); }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return ring_.dropped(); }
  [[nodiscard]] std::uint64_t written() const noexcept { return written_.load(std::memory_order_relaxed); }
  [[nodiscard]] SpscRing<LogRecord>& ring() noexcept { return ring_; }

 private:
  void run();
  SpscRing<LogRecord> ring_;
  std::FILE* file_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
};

/// Formats one record as a log line (no newline). Not RT-safe.
std::string format_record(const LogRecord& r);

}  // namespace stride::firmware
