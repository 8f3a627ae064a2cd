#include "stride/firmware/rt.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace stride::firmware {

namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;

__attribute__((noinline)) void prefault_stack(std::uint32_t bytes) {
  // Touch every page of a stack region so later growth does not page-fault on the RT path.
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char buf[kChunk];
  std::memset(const_cast<unsigned char*>(buf), 0, kChunk);
  if (bytes > kChunk) prefault_stack(bytes - static_cast<std::uint32_t>(kChunk));
}
}  // namespace

std::int64_t monotonic_ns() noexcept {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerS + t.tv_nsec;
}

void setup_rt_process(const RtConfig& cfg, RtSetupReport& report) {
  if (!cfg.lock_memory) {
    report.memory_locked = false;
    return;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report.memory_locked = true;
  } else {
    report.warnings.push_back(
        std::string("mlockall failed (") + std::strerror(errno) +
        "): pages may fault on the RT path; raise LimitMEMLOCK / run with CAP_IPC_LOCK");
  }
}

void setup_rt_thread(const RtConfig& cfg, RtSetupReport& report) {
  sched_param sp{};
  sp.sched_priority = cfg.priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (e == 0) {
    report.sched_fifo = true;
  } else {
    report.warnings.push_back("SCHED_FIFO priority " + std::to_string(cfg.priority) + " not permitted (" +
                              std::strerror(e) +
                              "): running SCHED_OTHER, degraded timing; set LimitRTPRIO / CAP_SYS_NICE");
  }
  if (cfg.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cfg.cpu, &set);
    const int a = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (a == 0) {
      report.affinity = true;
    } else {
      report.warnings.push_back("CPU affinity to CPU " + std::to_string(cfg.cpu) + " not permitted (" +
                                std::strerror(a) + "): the RT thread may migrate");
    }
  } else {
    report.affinity = true;
  }
  if (cfg.stack_prefault_bytes > 0) {
    prefault_stack(cfg.stack_prefault_bytes);
    report.stack_prefaulted = true;
  }
}

Percentiles percentiles(std::vector<std::int32_t> s) {
  Percentiles p;
  p.n = s.size();
  if (s.empty()) return p;
  std::sort(s.begin(), s.end());
  auto at = [&](double q) {
    std::size_t i = static_cast<std::size_t>(q * static_cast<double>(s.size() - 1) + 0.5);
    return static_cast<double>(s[std::min(i, s.size() - 1)]);
  };
  p.p50 = at(0.50);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = static_cast<double>(s.back());
  return p;
}

LoopStats run_realtime(FirmwareCycle& cycle, std::int64_t period_ns, const std::atomic<bool>& stop,
                       std::uint64_t max_cycles, TimingRecorder* recorder, bool degraded_rt,
                       std::int64_t warm_lead_ns) noexcept {
  LoopStats st;
  CycleTiming timing;
  timing.degraded_rt = degraded_rt;
  std::uint32_t consecutive = 0;
  std::int64_t next = monotonic_ns() + period_ns;
  while (!stop.load(std::memory_order_relaxed) && (max_cycles == 0 || st.cycles < max_cycles)) {
    std::int64_t wake = 0;
    const std::int64_t latency = wait_for_period(
        next, warm_lead_ns, [&] { cycle.warm(next); }, &wake);
    timing.wake_latency_ns = static_cast<std::int32_t>(std::min<std::int64_t>(latency, INT32_MAX));
    timing.consecutive_overruns = consecutive;
    timing.overruns = st.overruns;
    cycle.cycle(next, timing);  // the cycle runs at its nominal time: freshness is judged against it
    const std::int64_t end = monotonic_ns();
    const auto compute = static_cast<std::int32_t>(std::min<std::int64_t>(end - wake, INT32_MAX));
    timing.last_compute_ns = compute;
    if (recorder != nullptr) recorder->add(timing.wake_latency_ns, compute);
    st.max_latency_ns = std::max(st.max_latency_ns, timing.wake_latency_ns);
    st.max_compute_ns = std::max(st.max_compute_ns, compute);
    ++st.cycles;
    next += period_ns;
    if (end > next) {  // overran into the next period
      ++st.overruns;
      ++consecutive;
      st.max_consecutive_overruns = std::max(st.max_consecutive_overruns, consecutive);
      const std::int64_t behind = (end - next) / period_ns + 1;
      st.missed_periods += static_cast<std::uint64_t>(behind - 1);
      next += (behind - 1) * period_ns;  // skip to the next boundary still ahead of us
      if (end > next) next += period_ns;
    } else {
      consecutive = 0;
    }
  }
  return st;
}

LoopStats run_lockstep(FirmwareCycle& cycle, RobotIo& io, std::int64_t period_ns,
                       const std::atomic<bool>& stop, std::uint64_t max_cycles, std::int64_t step_timeout_ns,
                       TimingRecorder* recorder, std::uint32_t max_consecutive_timeouts) noexcept {
  LoopStats st;
  CycleTiming timing;
  std::uint32_t consecutive = 0;
  std::int64_t t_sim = 0;
  bool ever_stepped = false;  // a simulator that has not started yet is not lost
  while (!stop.load(std::memory_order_relaxed) && (max_cycles == 0 || st.cycles < max_cycles)) {
    const std::int64_t w0 = monotonic_ns();
    const bool stepped = io.wait_step(step_timeout_ns);
    const std::int64_t wake = monotonic_ns();
    if (!stepped) {
      ++st.overruns;
      ++consecutive;
      st.max_consecutive_overruns = std::max(st.max_consecutive_overruns, consecutive);
    } else {
      consecutive = 0;
    }
    timing.consecutive_overruns = consecutive;
    timing.overruns = st.overruns;
    // The cycle (and so the log) sees no wall-clock timing in lockstep: the same
    // inputs then give a bitwise-identical log. The real figures go to the stats.
    const auto wake_ns = static_cast<std::int32_t>(std::min<std::int64_t>(wake - w0, INT32_MAX));
    timing.wake_latency_ns = 0;
    timing.last_compute_ns = 0;
    cycle.cycle(t_sim, timing);
    const std::int64_t end = monotonic_ns();
    const auto compute = static_cast<std::int32_t>(std::min<std::int64_t>(end - wake, INT32_MAX));
    if (recorder != nullptr) recorder->add(wake_ns, compute);
    st.max_compute_ns = std::max(st.max_compute_ns, compute);
    ++st.cycles;
    t_sim += period_ns;
    ever_stepped = ever_stepped || (stepped && st.cycles > 0);  // the first wait has nothing to wait for
    if (max_consecutive_timeouts > 0 && ever_stepped && consecutive >= max_consecutive_timeouts) {
      st.clock_lost = true;  // the simulator is the clock and has stopped: no more cycles to run
      break;
    }
  }
  return st;
}

}  // namespace stride::firmware
