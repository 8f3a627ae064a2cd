// VirtualBus: user-space CAN bus in POSIX shared memory (see virtual_bus.h).
#include "stride/drivers/virtual_bus.h"

#include <fcntl.h>
#include <linux/futex.h>
#include <pthread.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#include "stride/drivers/frame_timing.h"

namespace stride::drivers {
namespace {

constexpr std::uint32_t kMagic = 0x53564253;  // "SBVS"
constexpr std::uint32_t kVersion = 1;
constexpr int kMaxEndpoints = 32;
constexpr std::uint32_t kMaxPending = 256;
constexpr std::uint64_t kRingSize = 4096;  // power of two

struct Slot {
  CanFrame frame;
  std::uint64_t seq;
  std::int64_t t_deliver_ns;
  std::int32_t sender;
  std::uint32_t pad;
};

struct Pending {
  CanFrame frame;
  std::int64_t t_enq_ns;
  std::uint64_t order;
  std::int32_t sender;
  std::uint32_t pad;
};

struct EndpointRec {
  std::uint32_t in_use;
  std::int32_t pid;
  std::array<char, 16> name;
  std::uint8_t state;  // BusState
  std::uint8_t pad[7];
  std::int64_t bus_off_t_ns;      // when it went bus-off
  std::int64_t bus_off_until_ns;  // the fault clears
  std::uint64_t off_gen;          // bus-off count
  std::uint64_t lost_gen;         // frames of this sender lost (fault injection)
};

struct Shared {
  std::atomic<std::uint32_t> magic;
  std::uint32_t version;
  pthread_mutex_t mu;
  std::atomic<std::uint32_t> wake;     // futex word
  std::atomic<std::uint32_t> waiters;  // endpoints blocked in wait_readable()
  VirtualBusConfig cfg;
  std::int64_t bus_free_at_ns;
  std::uint64_t next_seq;
  std::uint64_t order;
  std::uint64_t head;
  VirtualBus::BusStats stats;
  EndpointRec eps[kMaxEndpoints];
  std::uint32_t npending;
  Pending pending[kMaxPending];
  Slot ring[kRingSize];
};

std::int64_t mono_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::uint64_t splitmix(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
double unit(std::uint64_t x) noexcept { return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0); }

std::string shm_name(const std::string& bus) { return "/stride-vbus-" + bus; }

void lock(Shared* s) noexcept {
  const int rc = pthread_mutex_lock(&s->mu);
  if (rc == EOWNERDEAD) pthread_mutex_consistent(&s->mu);
}
void unlock(Shared* s) noexcept { pthread_mutex_unlock(&s->mu); }

void futex_wake(std::atomic<std::uint32_t>* w) noexcept {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(w), FUTEX_WAKE, INT32_MAX, nullptr, nullptr, 0);
}
void futex_wait(std::atomic<std::uint32_t>* w, std::uint32_t val, std::int64_t timeout_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(timeout_ns % 1000000000LL);
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(w), FUTEX_WAIT, val, &ts, nullptr, 0);
}

/// Wakes blocked waiters; a system call only when someone waits.
void notify(Shared* s) noexcept {
  s->wake.fetch_add(1, std::memory_order_seq_cst);
  if (s->waiters.load(std::memory_order_seq_cst) != 0) futex_wake(&s->wake);
}

bool name_eq(const std::array<char, 16>& a, const std::array<char, 16>& b) noexcept {
  return std::strncmp(a.data(), b.data(), a.size()) == 0;
}

}  // namespace

struct VirtualBus::Impl {
  Shared* sh = nullptr;
  std::size_t map_size = 0;
  int ep = -1;
  std::string label;
  std::uint64_t cursor = 0;
  std::array<CanFilter, kMaxFilters> filters{};
  std::size_t nfilters = 0;
  RestartPolicy policy{};
  BusCounters c{};
  std::uint64_t seen_off_gen = 0;
  std::uint64_t seen_lost = 0;
  std::uint32_t restarts_done = 0;
  bool latched = false;
  BusState last_state = BusState::kErrorActive;

  ~Impl() {
    if (sh != nullptr) {
      if (ep >= 0) {
        lock(sh);
        sh->eps[ep].in_use = 0;
        unlock(sh);
      }
      munmap(sh, map_size);
    }
  }

  std::int64_t now() const noexcept {
    return sh->cfg.timing == VirtualBusConfig::Timing::kLogical ? sh->bus_free_at_ns : mono_ns();
  }

  bool passes(const CanFrame& f) const noexcept {
    if (nfilters == 0) return true;
    for (std::size_t i = 0; i < nfilters; ++i) {
      const CanFilter& fl = filters[i];
      if (fl.extended == f.extended() && (f.id & fl.mask) == (fl.id & fl.mask)) return true;
    }
    return false;
  }

  // Moves frames whose transmission has ended from `pending` to the ring. Lock held.
  bool advance(std::int64_t t_now) noexcept {
    Shared& s = *sh;
    const bool logical = s.cfg.timing == VirtualBusConfig::Timing::kLogical;
    bool delivered = false;
    while (s.npending > 0) {
      std::int64_t earliest = s.pending[0].t_enq_ns;
      for (std::uint32_t i = 1; i < s.npending; ++i)
        if (s.pending[i].t_enq_ns < earliest) earliest = s.pending[i].t_enq_ns;
      const std::int64_t t_start = s.bus_free_at_ns > earliest ? s.bus_free_at_ns : earliest;
      // Arbitration among the frames waiting at t_start: lowest identifier wins
      // (standard before extended with the same base id), then the oldest.
      std::uint32_t win = kMaxPending;
      for (std::uint32_t i = 0; i < s.npending; ++i) {
        const Pending& p = s.pending[i];
        if (p.t_enq_ns > t_start) continue;
        // Each controller transmits its own queue in FIFO order (SocketCAN's
        // qdisc): only the oldest waiting frame of a sender takes part.
        bool oldest = true;
        for (std::uint32_t j = 0; j < s.npending && oldest; ++j)
          if (s.pending[j].sender == p.sender && s.pending[j].order < p.order) oldest = false;
        if (!oldest) continue;
        if (win == kMaxPending) {
          win = i;
          continue;
        }
        const Pending& w = s.pending[win];
        const std::uint64_t kp =
            (static_cast<std::uint64_t>(p.frame.extended() ? p.frame.id : p.frame.id << 18) << 1) |
            (p.frame.extended() ? 1u : 0u);
        const std::uint64_t kw =
            (static_cast<std::uint64_t>(w.frame.extended() ? w.frame.id : w.frame.id << 18) << 1) |
            (w.frame.extended() ? 1u : 0u);
        if (kp < kw || (kp == kw && p.order < w.order)) win = i;
      }
      const Pending p = s.pending[win];
      const std::int64_t dt = frame_time_ns(p.frame, s.cfg.bitrate_bps, s.cfg.data_bitrate_bps);
      const std::int64_t t_end = t_start + dt;
      if (!logical && t_end > t_now) break;
      s.pending[win] = s.pending[s.npending - 1];
      --s.npending;
      s.bus_free_at_ns = t_end;
      const std::uint64_t seq = ++s.next_seq;
      s.stats.frames = seq;
      s.stats.busy_ns += dt;
      s.stats.modelled_now_ns = t_end;
      if (t_start - p.t_enq_ns > s.stats.max_arb_delay_ns) s.stats.max_arb_delay_ns = t_start - p.t_enq_ns;
      // Faults, drawn from the frame's sequence number.
      const FaultConfig& fc = s.cfg.faults;
      if (fc.bus_off_at_frame != 0 && seq == fc.bus_off_at_frame) {
        for (EndpointRec& e : s.eps) {
          if (e.in_use != 0 && name_eq(e.name, fc.bus_off_endpoint)) {
            e.state = static_cast<std::uint8_t>(BusState::kBusOff);
            e.bus_off_t_ns = t_end;
            e.bus_off_until_ns = t_end + fc.bus_off_ns;
            ++e.off_gen;
          }
        }
        // The bus-off endpoint's waiting frames never go out.
        for (std::uint32_t i = 0; i < s.npending;) {
          const EndpointRec& e = s.eps[s.pending[i].sender];
          if (e.state == static_cast<std::uint8_t>(BusState::kBusOff)) {
            s.pending[i] = s.pending[s.npending - 1];
            --s.npending;
          } else {
            ++i;
          }
        }
      }
      const std::uint64_t r = splitmix(fc.seed ^ (seq * 0xD1B54A32D192ED03ULL));
      if (fc.loss_rate > 0.0 && unit(r) < fc.loss_rate) {
        ++s.eps[p.sender].lost_gen;
        delivered = true;
        continue;
      }
      Slot& slot = s.ring[s.head & (kRingSize - 1)];
      slot.frame = p.frame;
      slot.frame.t_rx_ns = t_end + fc.extra_delay_ns;
      slot.frame.reserved1 = 0;
      if (fc.corrupt_rate > 0.0 && p.frame.len > 0 && unit(splitmix(r)) < fc.corrupt_rate) {
        const std::uint64_t bit = splitmix(r ^ 0x5555) % (static_cast<std::uint64_t>(p.frame.len) * 8);
        slot.frame.data[bit / 8] = static_cast<std::uint8_t>(slot.frame.data[bit / 8] ^ (1u << (bit % 8)));
        slot.frame.reserved1 = 1;  // marks "corrupted" for the receivers' counters
      }
      slot.seq = seq;
      slot.t_deliver_ns = t_end + fc.extra_delay_ns;
      slot.sender = p.sender;
      ++s.head;
      delivered = true;
    }
    return delivered;
  }

  // Bus-off bookkeeping of this endpoint. Lock held.
  std::uint16_t update_state(std::int64_t t_now) noexcept {
    std::uint16_t ev = 0;
    EndpointRec& e = sh->eps[ep];
    if (e.off_gen != seen_off_gen) {
      seen_off_gen = e.off_gen;
      ++c.bus_off_events;
      ++c.error_frames;
      ev |= kEventBusOff | kEventErrorFrame;
    }
    if (e.lost_gen != seen_lost) {
      c.lost += e.lost_gen - seen_lost;
      seen_lost = e.lost_gen;
    }
    if (static_cast<BusState>(e.state) == BusState::kBusOff && !latched &&
        policy.mode == RestartPolicy::Mode::kAuto) {
      if (t_now >= e.bus_off_until_ns &&
          t_now >= e.bus_off_t_ns + static_cast<std::int64_t>(policy.delay_ms) * 1000000LL) {
        if (policy.max_restarts != 0 && restarts_done >= policy.max_restarts) {
          latched = true;
        } else {
          e.state = static_cast<std::uint8_t>(BusState::kErrorActive);
          ++restarts_done;
          ++c.restarts;
          cursor = sh->head;  // frames sent while off were never seen
          ev |= kEventRestarted;
        }
      }
    }
    last_state = static_cast<BusState>(e.state);
    return ev;
  }
};

bool parse_fault_spec(const std::string& spec, FaultConfig& out, std::string* error) {
  std::size_t pos = 0;
  while (pos < spec.size()) {
    std::size_t end = spec.find(',', pos);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(pos, end - pos);
    pos = end + 1;
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      if (error) *error = "fault spec item without '=': " + item;
      return false;
    }
    const std::string k = item.substr(0, eq);
    const std::string v = item.substr(eq + 1);
    char* endp = nullptr;
    const double d = std::strtod(v.c_str(), &endp);
    const bool num_ok = endp != nullptr && *endp == '\0' && !v.empty();
    if (k == "busoff_node") {
      out.bus_off_endpoint = {};
      std::strncpy(out.bus_off_endpoint.data(), v.c_str(), out.bus_off_endpoint.size() - 1);
      continue;
    }
    if (!num_ok || d < 0) {
      if (error) *error = "bad number in fault spec: " + item;
      return false;
    }
    // Bound before the integer casts below (a larger double cast to an integer is UB;
    // found by fuzz_drivers_bus_map). 1e12 ms / us / frames is far beyond any real run.
    if (!(d <= 1e12)) {
      if (error) *error = "number out of range (max 1e12) in fault spec: " + item;
      return false;
    }
    if (k == "loss")
      out.loss_rate = d;
    else if (k == "corrupt")
      out.corrupt_rate = d;
    else if (k == "delay_us")
      out.extra_delay_ns = static_cast<std::int64_t>(d * 1e3);
    else if (k == "busoff_at")
      out.bus_off_at_frame = static_cast<std::uint64_t>(d);
    else if (k == "busoff_ms")
      out.bus_off_ns = static_cast<std::int64_t>(d * 1e6);
    else if (k == "seed")
      out.seed = static_cast<std::uint64_t>(d);
    else {
      if (error) *error = "unknown fault spec key: " + k;
      return false;
    }
    if ((k == "loss" || k == "corrupt") && d > 1.0) {
      if (error) *error = "rate above 1: " + item;
      return false;
    }
  }
  return true;
}

namespace {
std::unique_ptr<VirtualBus::Impl> map_and_attach(int fd, std::size_t size, const std::string& bus,
                                                 const std::string& endpoint, std::string* error) {
  void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  if (p == MAP_FAILED) {
    if (error) *error = std::string("mmap: ") + std::strerror(errno);
    return nullptr;
  }
  auto impl = std::make_unique<VirtualBus::Impl>();
  impl->sh = static_cast<Shared*>(p);
  impl->map_size = size;
  impl->label = "vbus:" + bus + "/" + endpoint;
  Shared* s = impl->sh;
  lock(s);
  int slot = -1;
  for (int i = 0; i < kMaxEndpoints; ++i) {
    EndpointRec& e = s->eps[i];
    if (e.in_use == 0 || (e.pid > 0 && kill(e.pid, 0) != 0 && errno == ESRCH)) {
      slot = i;
      break;
    }
  }
  if (slot >= 0) {
    EndpointRec& e = s->eps[slot];
    std::memset(&e, 0, sizeof e);
    e.in_use = 1;
    e.pid = static_cast<std::int32_t>(getpid());
    std::strncpy(e.name.data(), endpoint.c_str(), e.name.size() - 1);
    e.state = static_cast<std::uint8_t>(BusState::kErrorActive);
    impl->ep = slot;
    impl->cursor = s->head;
  }
  unlock(s);
  if (slot < 0) {
    if (error) *error = "virtual bus " + bus + ": no free endpoint slot";
    return nullptr;
  }
  return impl;
}
}  // namespace

std::unique_ptr<VirtualBus> VirtualBus::create(const std::string& bus, const VirtualBusConfig& cfg,
                                               const std::string& endpoint, std::string* error) {
  const std::string nm = shm_name(bus);
  shm_unlink(nm.c_str());
  const int fd = shm_open(nm.c_str(), O_CREAT | O_EXCL | O_RDWR, 0600);
  if (fd < 0) {
    if (error) *error = "shm_open " + nm + ": " + std::strerror(errno);
    return nullptr;
  }
  const std::size_t size = sizeof(Shared);
  if (ftruncate(fd, static_cast<off_t>(size)) != 0) {
    if (error) *error = std::string("ftruncate: ") + std::strerror(errno);
    close(fd);
    return nullptr;
  }
  void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) {
    if (error) *error = std::string("mmap: ") + std::strerror(errno);
    close(fd);
    return nullptr;
  }
  auto* s = static_cast<Shared*>(p);  // zero-filled by ftruncate
  pthread_mutexattr_t a;
  pthread_mutexattr_init(&a);
  pthread_mutexattr_setpshared(&a, PTHREAD_PROCESS_SHARED);
  pthread_mutexattr_setrobust(&a, PTHREAD_MUTEX_ROBUST);
  pthread_mutex_init(&s->mu, &a);
  pthread_mutexattr_destroy(&a);
  s->version = kVersion;
  s->cfg = cfg;
  s->bus_free_at_ns = cfg.timing == VirtualBusConfig::Timing::kLogical ? 0 : mono_ns();
  s->magic.store(kMagic, std::memory_order_release);
  munmap(p, size);
  auto impl = map_and_attach(fd, size, bus, endpoint, error);
  if (!impl) return nullptr;
  return std::unique_ptr<VirtualBus>(new VirtualBus(std::move(impl)));
}

std::unique_ptr<VirtualBus> VirtualBus::attach(const std::string& bus, const std::string& endpoint,
                                               std::string* error, int wait_ms) {
  const std::string nm = shm_name(bus);
  const std::int64_t deadline = mono_ns() + static_cast<std::int64_t>(wait_ms) * 1000000LL;
  for (;;) {
    const int fd = shm_open(nm.c_str(), O_RDWR, 0600);
    if (fd >= 0) {
      struct stat st {};
      if (fstat(fd, &st) == 0 && static_cast<std::size_t>(st.st_size) >= sizeof(Shared)) {
        void* p = mmap(nullptr, sizeof(Shared), PROT_READ, MAP_SHARED, fd, 0);
        const bool ready = p != MAP_FAILED &&
                           static_cast<Shared*>(p)->magic.load(std::memory_order_acquire) == kMagic &&
                           static_cast<Shared*>(p)->version == kVersion;
        if (p != MAP_FAILED) munmap(p, sizeof(Shared));
        if (ready) {
          auto impl = map_and_attach(fd, sizeof(Shared), bus, endpoint, error);
          if (!impl) return nullptr;
          return std::unique_ptr<VirtualBus>(new VirtualBus(std::move(impl)));
        }
      }
      close(fd);
    }
    if (mono_ns() > deadline) {
      if (error) *error = "virtual bus " + bus + " does not exist (no creator within timeout)";
      return nullptr;
    }
    usleep(2000);
  }
}

void VirtualBus::unlink(const std::string& bus) { shm_unlink(shm_name(bus).c_str()); }

VirtualBus::VirtualBus(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VirtualBus::~VirtualBus() = default;

IoResult VirtualBus::read(std::span<CanFrame> out) noexcept {
  Impl& m = *impl_;
  Shared* s = m.sh;
  IoResult r;
  lock(s);
  const std::int64_t t = m.now();
  const bool delivered = m.advance(t);
  r.events |= m.update_state(t);
  if (m.last_state == BusState::kBusOff) {
    m.cursor = s->head;
    unlock(s);
    if (delivered) notify(s);
    r.status = Status::kFault;
    return r;
  }
  if (s->head - m.cursor > kRingSize) {
    m.c.rx_overflow += s->head - m.cursor - kRingSize;
    m.cursor = s->head - kRingSize;
    r.events |= kEventRxOverflow;
  }
  const bool logical = s->cfg.timing == VirtualBusConfig::Timing::kLogical;
  while (m.cursor < s->head && r.count < out.size()) {
    const Slot& sl = s->ring[m.cursor & (kRingSize - 1)];
    if (!logical && sl.t_deliver_ns > t) break;
    ++m.cursor;
    if (sl.sender == m.ep) continue;
    if (!m.passes(sl.frame)) {
      ++m.c.rx_filtered;
      continue;
    }
    CanFrame& f = out[r.count++];
    f = sl.frame;
    if (f.reserved1 != 0) ++m.c.rx_corrupted;
    f.reserved1 = 0;
  }
  unlock(s);
  if (delivered) notify(s);
  m.c.rx_frames += r.count;
  return r;
}

IoResult VirtualBus::write(std::span<const CanFrame> frames) noexcept {
  Impl& m = *impl_;
  Shared* s = m.sh;
  IoResult r;
  lock(s);
  const std::int64_t t = m.now();
  m.advance(t);
  r.events |= m.update_state(t);
  if (m.last_state == BusState::kBusOff) {
    // Logical timing has no wall clock: the time this controller spends
    // bus-off is modelled as the wire time of the frames it could not send
    // (the bus stays idle for it meanwhile), so that a restart policy's delay
    // passes while the owner keeps cycling.
    if (s->cfg.timing == VirtualBusConfig::Timing::kLogical)
      for (const CanFrame& f : frames)
        s->bus_free_at_ns += frame_time_ns(f, s->cfg.bitrate_bps, s->cfg.data_bitrate_bps);
    unlock(s);
    m.c.tx_dropped += frames.size();
    r.status = Status::kFault;
    return r;
  }
  for (const CanFrame& f : frames) {
    const bool fd = f.fd();
    if (!valid_len(f.len, fd) || (fd && !s->cfg.fd) || (f.extended() ? f.id > 0x1FFFFFFF : f.id > 0x7FF) ||
        (fd && f.rtr()) || f.error()) {
      r.status = Status::kInvalidArgument;
      break;
    }
    if (s->npending >= kMaxPending) {
      r.events |= kEventTxFull;
      break;
    }
    Pending& p = s->pending[s->npending++];
    p.frame = f;
    p.frame.t_rx_ns = 0;
    p.t_enq_ns = t;
    p.order = ++s->order;
    p.sender = m.ep;
    ++r.count;
  }
  const bool logical = s->cfg.timing == VirtualBusConfig::Timing::kLogical;
  if (logical) m.advance(t);
  unlock(s);
  m.c.tx_frames += r.count;
  m.c.tx_dropped += frames.size() - r.count;
  if (r.count > 0) notify(s);
  return r;
}

BusStatus VirtualBus::status() const noexcept {
  BusStatus st;
  st.state = impl_->last_state;
  st.fd_enabled = impl_->sh->cfg.fd;
  st.restart_latched = impl_->latched;
  st.tx_error_count = st.state == BusState::kBusOff ? 256 : 0;
  return st;
}

BusCounters VirtualBus::counters() const noexcept { return impl_->c; }

Status VirtualBus::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return Status::kInvalidArgument;
  impl_->nfilters = filters.size();
  for (std::size_t i = 0; i < filters.size(); ++i) impl_->filters[i] = filters[i];
  return Status::kOk;
}

void VirtualBus::set_restart_policy(const RestartPolicy& policy) noexcept { impl_->policy = policy; }

void VirtualBus::poll_restart() noexcept {
  lock(impl_->sh);
  impl_->update_state(impl_->now());
  unlock(impl_->sh);
}

Status VirtualBus::restart() noexcept {
  Impl& m = *impl_;
  lock(m.sh);
  EndpointRec& e = m.sh->eps[m.ep];
  Status st = Status::kOk;
  if (static_cast<BusState>(e.state) == BusState::kBusOff) {
    if (m.now() < e.bus_off_until_ns) {
      st = Status::kNotReady;  // the fault is still there: it would go bus-off again
    } else {
      e.state = static_cast<std::uint8_t>(BusState::kErrorActive);
      ++m.c.restarts;
      m.cursor = m.sh->head;
    }
  }
  m.latched = false;
  m.restarts_done = 0;
  m.last_state = static_cast<BusState>(e.state);
  unlock(m.sh);
  return st;
}

bool VirtualBus::wait_readable(std::int64_t timeout_ns) noexcept {
  Impl& m = *impl_;
  Shared* s = m.sh;
  const std::int64_t deadline = mono_ns() + (timeout_ns < 0 ? 0 : timeout_ns);
  for (;;) {
    const std::uint32_t w = s->wake.load(std::memory_order_acquire);
    lock(s);
    const std::int64_t t = m.now();
    const bool delivered = m.advance(t);
    const bool logical = s->cfg.timing == VirtualBusConfig::Timing::kLogical;
    bool ready = false;
    std::int64_t next = INT64_MAX;
    for (std::uint64_t i = m.cursor; i < s->head; ++i) {
      const Slot& sl = s->ring[i & (kRingSize - 1)];
      if (!logical && sl.t_deliver_ns > t) {
        next = sl.t_deliver_ns;
        break;
      }
      if (sl.sender != m.ep && m.passes(sl.frame)) {
        ready = true;
        break;
      }
    }
    if (!logical) {
      for (std::uint32_t i = 0; i < s->npending; ++i) {
        const Pending& p = s->pending[i];
        const std::int64_t st = s->bus_free_at_ns > p.t_enq_ns ? s->bus_free_at_ns : p.t_enq_ns;
        const std::int64_t e = st + frame_time_ns(p.frame, s->cfg.bitrate_bps, s->cfg.data_bitrate_bps);
        if (e < next) next = e;
      }
    }
    unlock(s);
    if (delivered) notify(s);
    if (ready) return true;
    const std::int64_t now = mono_ns();
    if (now >= deadline) return false;
    std::int64_t sleep = deadline - now;
    if (next != INT64_MAX && !logical) {
      const std::int64_t until = next - now;
      if (until < sleep) sleep = until < 1000 ? 1000 : until;
    }
    if (!delivered) {
      s->waiters.fetch_add(1, std::memory_order_seq_cst);
      if (s->wake.load(std::memory_order_seq_cst) == w) futex_wait(&s->wake, w, sleep);
      s->waiters.fetch_sub(1, std::memory_order_seq_cst);
    }
  }
}

const char* VirtualBus::name() const noexcept { return impl_->label.c_str(); }

void VirtualBus::set_faults(const FaultConfig& faults) noexcept {
  lock(impl_->sh);
  impl_->sh->cfg.faults = faults;
  unlock(impl_->sh);
}

VirtualBus::BusStats VirtualBus::bus_stats() const noexcept {
  lock(impl_->sh);
  const BusStats st = impl_->sh->stats;
  unlock(impl_->sh);
  return st;
}

}  // namespace stride::drivers
