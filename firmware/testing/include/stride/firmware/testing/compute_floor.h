#pragma once
/// @file compute_floor.h
/// The machine's timing floor for a fixed amount of work: the reference that a
/// compute-time percentile is compared with, as cyclictest is for wake-up latency.
///
/// A compute-time tail (p99.9) is the work plus whatever the machine does to the
/// thread while it runs: interrupts, a hypervisor's exits and steal, cache and
/// memory contention from the other core. A kernel whose work is fixed and known,
/// a dependency chain of floating-point operations that touches no memory, has no
/// tail of its own, so its p99.9 at a given median is that machine's floor: no
/// code of that median can have a smaller p99.9 on that machine. Measured in the
/// same run, on the same thread settings, beside the code under test.
///
/// Header-only, no dependencies beyond the standard library; RT-safe after
/// calibrate() (run() does no allocation and no system call besides the vDSO clock).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace stride::firmware {

class ComputeFloor {
 public:
  /// Runs the fixed kernel: `iterations_` steps of a two-variable FP recurrence.
  /// Its result goes to a volatile member, so that the work cannot be elided.
  void run(double seed) noexcept {
    double a = seed, b = 1.0;
    for (std::int64_t i = 0; i < iterations_; ++i) {
      a = a * 1.0000001 + 1e-9;
      b = b * 0.9999999 + a * 1e-12;
    }
    result_ = a + b;
  }

  /// Times one run() with the steady clock, ns.
  [[nodiscard]] std::int64_t timed_run_ns(double seed) noexcept {
    const auto t0 = std::chrono::steady_clock::now();
    run(seed);
    const auto t1 = std::chrono::steady_clock::now();
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  }

  /// Sets the iteration count so that the kernel's median time is about
  /// `target_ns` on this thread now (fastest of repeated runs per trial, then
  /// scaled). Not RT (a few ms of work).
  void calibrate(std::int64_t target_ns) {
    iterations_ = 1000;
    for (int round = 0; round < 4; ++round) {
      std::vector<std::int64_t> t(101);
      for (auto& x : t) x = timed_run_ns(static_cast<double>(round));
      std::nth_element(t.begin(), t.begin() + 50, t.end());
      const double per_iter_ns =
          static_cast<double>(std::max<std::int64_t>(t[50], 1)) / static_cast<double>(iterations_);
      iterations_ =
          std::max<std::int64_t>(1, static_cast<std::int64_t>(static_cast<double>(target_ns) / per_iter_ns));
    }
  }

  [[nodiscard]] std::int64_t iterations() const noexcept { return iterations_; }

 private:
  std::int64_t iterations_ = 1000;
  volatile double result_ = 0;  ///< run()'s result: keeps the kernel observable
};

/// The same idea for work that touches memory: a dependent chase through a
/// buffer of `working_set_bytes` (cache lines in a seeded random cyclic order,
/// so no prefetcher helps), calibrated to a target median like ComputeFloor.
/// Its p99.9 at a median and working set adds what the ALU kernel cannot show:
/// cache lines evicted while the thread slept (by the other core, other
/// processes on this one) and memory contention. Compare a controller whose
/// tail exceeds ComputeFloor's with this kernel at a working set like its own.
class MemoryFloor {
 public:
  static constexpr std::size_t kLineBytes = 64;

  /// Allocates the buffer and links its lines (not RT).
  explicit MemoryFloor(std::size_t working_set_bytes, std::uint64_t seed = 1)
      : lines_(std::max<std::size_t>(working_set_bytes / kLineBytes, 2)), buf_(lines_ * kLineWords) {
    std::vector<std::size_t> order(lines_);
    for (std::size_t i = 0; i < lines_; ++i) order[i] = i;
    std::uint64_t x = seed * 0x9E3779B97F4A7C15ull + 1;  // xorshift64: seeded, deterministic
    for (std::size_t i = lines_ - 1; i > 0; --i) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      std::swap(order[i], order[x % (i + 1)]);
    }
    for (std::size_t i = 0; i < lines_; ++i)
      buf_[order[i] * kLineWords] = order[(i + 1) % lines_] * kLineWords;
  }

  /// Follows `steps_` links from where the last run stopped (RT-safe: no allocation, no system call).
  void run() noexcept {
    std::size_t at = at_;
    for (std::int64_t i = 0; i < steps_; ++i) at = buf_[at];
    at_ = at;
  }

  [[nodiscard]] std::int64_t timed_run_ns() noexcept {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    const auto t1 = std::chrono::steady_clock::now();
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  }

  /// Sets the step count so that the median run takes about `target_ns` now,
  /// with the buffer warm (as a controller's data is between back-to-back cycles). Not RT.
  void calibrate(std::int64_t target_ns) {
    steps_ = static_cast<std::int64_t>(lines_);
    for (int round = 0; round < 4; ++round) {
      std::vector<std::int64_t> t(101);
      for (auto& v : t) v = timed_run_ns();
      std::nth_element(t.begin(), t.begin() + 50, t.end());
      const double per_step_ns =
          static_cast<double>(std::max<std::int64_t>(t[50], 1)) / static_cast<double>(steps_);
      steps_ =
          std::max<std::int64_t>(1, static_cast<std::int64_t>(static_cast<double>(target_ns) / per_step_ns));
    }
  }

  [[nodiscard]] std::size_t working_set_bytes() const noexcept { return lines_ * kLineBytes; }
  [[nodiscard]] std::int64_t steps() const noexcept { return steps_; }

 private:
  static constexpr std::size_t kLineWords = kLineBytes / sizeof(std::size_t);
  std::size_t lines_;
  std::vector<std::size_t> buf_;  ///< one link per line (the first word), the rest padding
  std::int64_t steps_ = 1;
  volatile std::size_t at_ = 0;  ///< where the chase stopped: keeps it observable
};

}  // namespace stride::firmware
