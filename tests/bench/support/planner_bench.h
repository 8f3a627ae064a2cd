#pragma once
/// @file
/// What the step-planner benchmarks share (tests/bench/policy, tests/bench/dcm): the
/// real embedded tables, the point-mass walk whose states feed the ICS coordinator,
/// per-call wall-time samples and their percentiles as benchmark counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/pointmass/walker.h"
#include "stride/tables/blobs.h"

namespace stride::bench {

/// The embedded tables, assembled once.
struct RealTables {
  core::policy::PolicyTables walking;
  core::policy::StandingTables standing;
  core::policy::AssemblyReport report;
  core::Status st = core::Status::kNotReady;
  RealTables() {
    st = core::policy::assemble_policy_tables(stride::tables::embedded_blobs(), &walking, &standing, &report);
  }
};
inline const RealTables& real_tables() {
  static const RealTables r;
  return r;
}

/// The coordinator's inputs of a walk: every cycle (single and double support) of 20 s
/// of the point-mass walker at v_des 0.56, pushed laterally (0.38 m/s) every 3 s,
/// alternating sides (so the tables' working set moves as on the robot).
inline const std::vector<core::policy::CoordinatorInputs>& pointmass_walk_states() {
  static const std::vector<core::policy::CoordinatorInputs> v = [] {
    std::vector<core::policy::CoordinatorInputs> r;
    core::policy::Coordinator c;
    if (core::policy::Coordinator::build(real_tables().walking, core::policy::CoordinatorConfig{}, &c) !=
        core::Status::kOk)
      return r;
    stride::pointmass::PointMassWalker w(c);
    w.v_des_mps = 0.56;
    double next_push = 3.0, dir = 1.0;
    while (w.s.t_s < 20.0 && w.step()) {
      r.push_back(w.inputs());
      if (w.s.t_s >= next_push) {
        w.push(0.0, dir * 0.38);
        dir = -dir;
        next_push += 3.0;
      }
    }
    return r;
  }();
  return v;
}

using Clock = std::chrono::steady_clock;
inline double elapsed_ns(Clock::time_point t0, Clock::time_point t1) {
  return std::chrono::duration<double, std::nano>(t1 - t0).count();
}

/// Percentile p (0..1) of sorted samples.
inline double pct(const std::vector<double>& v, double p) {
  return v.empty() ? 0.0
                   : v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

/// Per-call samples [ns] in a buffer touched before the timed loop (first-touch page
/// faults while it runs would pollute the caches between calls); past its capacity
/// further samples are dropped.
class Samples {
 public:
  explicit Samples(std::size_t capacity = std::size_t{1} << 20) : v_(capacity, 0.0) {}
  void add(double ns) {
    if (n_ < v_.size()) v_[n_++] = ns;
  }
  /// The samples so far, sorted (call once, after the loop).
  const std::vector<double>& sorted() {
    v_.resize(n_);
    std::sort(v_.begin(), v_.end());
    return v_;
  }
  [[nodiscard]] std::size_t size() const { return n_; }

 private:
  std::vector<double> v_;
  std::size_t n_ = 0;
};

/// prefix + "median_ns", "p99_ns", "p999_ns" of sorted samples as counters.
inline void put_percentiles(benchmark::State& state, const std::string& prefix,
                            const std::vector<double>& sorted) {
  state.counters[prefix + "median_ns"] = pct(sorted, 0.5);
  state.counters[prefix + "p99_ns"] = pct(sorted, 0.99);
  state.counters[prefix + "p999_ns"] = pct(sorted, 0.999);
}

/// The median wall time of f(i) over i = 0 .. n-1, each call timed alone (a warm-up
/// pass that also calibrates a compute floor).
template <class F>
double median_ns(F&& f, std::size_t n) {
  std::vector<double> t;
  t.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    f(i);
    t.push_back(elapsed_ns(t0, Clock::now()));
  }
  if (t.empty()) return 0.0;
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

}  // namespace stride::bench
