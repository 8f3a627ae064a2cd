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
#include <cstdint>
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
      const double per_iter_ns = static_cast<double>(std::max<std::int64_t>(t[50], 1)) / static_cast<double>(iterations_);
      iterations_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(static_cast<double>(target_ns) / per_iter_ns));
    }
  }

  [[nodiscard]] std::int64_t iterations() const noexcept { return iterations_; }

 private:
  std::int64_t iterations_ = 1000;
  volatile double result_ = 0;  ///< run()'s result: keeps the kernel observable
};

}  // namespace stride::firmware
