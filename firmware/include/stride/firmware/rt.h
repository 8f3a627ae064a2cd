#pragma once
/// @file
/// The RT thread: process and thread set-up (mlockall, a prefaulted stack,
/// SCHED_FIFO priority, CPU affinity) with a warning and a degraded mode when
/// not permitted, and the two loops that drive FirmwareCycle:
///  - run_realtime(): absolute-time clock_nanosleep(CLOCK_MONOTONIC,
///    TIMER_ABSTIME) at the configured period; wake-up latency and compute time
///    measured every cycle; an overrun is a cycle that ends after the next
///    wake-up time (the loop then skips to the next period boundary, counting
///    the missed periods);
///  - run_lockstep(): the simulator is the clock: each cycle waits for the
///    simulator's step (RobotIo::wait_step) and runs at simulated time
///    k * period.

#include <time.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "stride/firmware/config.h"
#include "stride/firmware/cycle.h"

namespace stride::firmware {

struct RtSetupReport {
  bool memory_locked = false;
  bool stack_prefaulted = false;
  bool sched_fifo = false;
  bool affinity = false;  ///< true also when no affinity was asked for
  std::vector<std::string> warnings;
  /// Some RT setting was asked for and not granted: the firmware runs, degraded.
  [[nodiscard]] bool degraded() const noexcept { return !warnings.empty(); }
};

/// mlockall(MCL_CURRENT | MCL_FUTURE) when cfg.lock_memory. Process-wide: call
/// once from main, before the threads start. Not RT-safe.
void setup_rt_process(const RtConfig& cfg, RtSetupReport& report);
/// On the RT thread itself: SCHED_FIFO at cfg.priority, affinity to cfg.cpu,
/// and prefaults cfg.stack_prefault_bytes of stack. Not RT-safe (call before the loop).
void setup_rt_thread(const RtConfig& cfg, RtSetupReport& report);

/// Monotonic time, ns (vDSO clock_gettime: no system call). RT-safe.
[[nodiscard]] std::int64_t monotonic_ns() noexcept;

/// Fixed-capacity sample store for the jitter tool. reserve() allocates (not
/// RT); add() is RT-safe and drops (counts) samples beyond the capacity.
class TimingRecorder {
 public:
  explicit TimingRecorder(std::size_t capacity) {
    latency_ns_.reserve(capacity);
    compute_ns_.reserve(capacity);
  }
  void add(std::int32_t latency_ns, std::int32_t compute_ns) noexcept {
    if (latency_ns_.size() == latency_ns_.capacity()) {
      ++dropped_;
      return;
    }
    latency_ns_.push_back(latency_ns);  // within capacity: no allocation
    compute_ns_.push_back(compute_ns);
  }
  [[nodiscard]] const std::vector<std::int32_t>& latency_ns() const noexcept { return latency_ns_; }
  [[nodiscard]] const std::vector<std::int32_t>& compute_ns() const noexcept { return compute_ns_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::vector<std::int32_t> latency_ns_;
  std::vector<std::int32_t> compute_ns_;
  std::uint64_t dropped_ = 0;
};

/// Percentiles of a sample set (copied and sorted: not RT-safe).
struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  std::size_t n = 0;
};
[[nodiscard]] Percentiles percentiles(std::vector<std::int32_t> samples);

struct LoopStats {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;        ///< cycles that ended after the next wake-up time
  std::uint64_t missed_periods = 0;  ///< periods skipped to catch up
  std::uint32_t max_consecutive_overruns = 0;
  std::int32_t max_latency_ns = 0;
  std::int32_t max_compute_ns = 0;
  bool clock_lost = false;  ///< lockstep: ended because the simulator stopped stepping
};

/// Monotonic nanoseconds as a timespec (for clock_nanosleep). RT-safe.
inline timespec to_timespec(std::int64_t ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return t;
}

/// Sleeps (absolute CLOCK_MONOTONIC) until `period_ns_at - lead_ns`; with lead_ns > 0
/// then calls warm() and spins to `period_ns_at`. Returns the wake-up latency (ns
/// after the requested wake); *start_ns = when the period's work may start (the
/// period, or later if the wake or the warm-up was late). RT-safe if warm() is
/// (a template: no std::function in the loop).
template <class Warm>
std::int64_t wait_for_period(std::int64_t period_ns_at, std::int64_t lead_ns, Warm&& warm,
                             std::int64_t* start_ns) noexcept {
  const std::int64_t wake_at = period_ns_at - lead_ns;
  const timespec ts = to_timespec(wake_at);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  std::int64_t now = monotonic_ns();
  const std::int64_t latency = now - wake_at;
  if (lead_ns > 0) {
    warm();
    // Spin to the period (bounded: at most lead_ns after a punctual wake).
    for (now = monotonic_ns(); now < period_ns_at; now = monotonic_ns()) {
    }
  }
  *start_ns = now;
  return latency;
}

/// Runs cycle.cycle() every period until `stop` is set or max_cycles (0 =
/// unbounded) have run. Call on the RT thread after setup_rt_thread(). The loop
/// itself makes no system call besides clock_nanosleep. RT-safe.
/// warm_lead_ns > 0: the loop wakes that long before each period, calls
/// cycle.warm() and spins to the period; the wake-up latency is then the
/// early wake's (what the OS delivered), the compute time runs from the period
/// (or from the end of the warm-up, if later) to the end of the cycle.
LoopStats run_realtime(FirmwareCycle& cycle, std::int64_t period_ns, const std::atomic<bool>& stop,
                       std::uint64_t max_cycles, TimingRecorder* recorder, bool degraded_rt,
                       std::int64_t warm_lead_ns = 0) noexcept;

/// Lockstep: waits for the simulator's step through RobotIo::wait_step() (up to
/// step_timeout_ns; a timeout is counted as an overrun, so a simulator that
/// stops sends the robot to safe stop through the overrun check) and runs the
/// cycle at simulated time t0_ns + k * period_ns. In lockstep the simulator is
/// the clock: once it has stepped, after `max_consecutive_timeouts` timeouts in a row (0 = never) the
/// loop ends with LoopStats::clock_lost (the overrun check has sent the robot to
/// safe stop by then), instead of waiting out a timeout per cycle. RT-safe.
LoopStats run_lockstep(FirmwareCycle& cycle, RobotIo& io, std::int64_t period_ns,
                       const std::atomic<bool>& stop, std::uint64_t max_cycles, std::int64_t step_timeout_ns,
                       TimingRecorder* recorder, std::uint32_t max_consecutive_timeouts = 0) noexcept;

}  // namespace stride::firmware
