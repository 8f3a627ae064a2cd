// InProcessBus: endpoints of an in-memory hub (see inprocess_bus.h).
#include "stride/drivers/inprocess_bus.h"

#include <chrono>

namespace stride::drivers {

InProcessHub::InProcessHub(std::string name, std::size_t ring_frames, bool fd)
    : name_(std::move(name)), fd_(fd), ring_(ring_frames == 0 ? 1 : ring_frames) {}
InProcessHub::~InProcessHub() = default;

std::unique_ptr<InProcessBus> InProcessHub::attach(const std::string& endpoint) {
  std::lock_guard<std::mutex> g(mu_);
  return std::unique_ptr<InProcessBus>(
      new InProcessBus(*this, next_endpoint_++, "inproc:" + name_ + "/" + endpoint, head_));
}

std::uint64_t InProcessHub::frames() const {
  std::lock_guard<std::mutex> g(mu_);
  return head_;
}

InProcessBus::InProcessBus(InProcessHub& hub, int id, std::string label, std::uint64_t cursor)
    : hub_(hub), id_(id), label_(std::move(label)), cursor_(cursor) {}

bool InProcessBus::passes(const CanFrame& f) const noexcept {
  if (nfilters_ == 0) return true;
  for (std::size_t i = 0; i < nfilters_; ++i)
    if (filters_[i].extended == f.extended() &&
        (f.id & filters_[i].mask) == (filters_[i].id & filters_[i].mask))
      return true;
  return false;
}

IoResult InProcessBus::read(std::span<CanFrame> out) noexcept {
  IoResult r;
  std::lock_guard<std::mutex> g(hub_.mu_);
  const std::uint64_t cap = hub_.ring_.size();
  if (hub_.head_ - cursor_ > cap) {
    c_.rx_overflow += hub_.head_ - cursor_ - cap;
    cursor_ = hub_.head_ - cap;
    r.events |= kEventRxOverflow;
  }
  while (cursor_ < hub_.head_ && r.count < out.size()) {
    const InProcessHub::Slot& s = hub_.ring_[cursor_ % cap];
    ++cursor_;
    if (s.sender == id_) continue;
    if (!passes(s.frame)) {
      ++c_.rx_filtered;
      continue;
    }
    out[r.count++] = s.frame;
  }
  c_.rx_frames += r.count;
  return r;
}

IoResult InProcessBus::write(std::span<const CanFrame> frames) noexcept {
  IoResult r;
  {
    std::lock_guard<std::mutex> g(hub_.mu_);
    const std::uint64_t cap = hub_.ring_.size();
    for (const CanFrame& f : frames) {
      const bool fd = f.fd();
      if (!valid_len(f.len, fd) || (fd && !hub_.fd_) || (f.extended() ? f.id > 0x1FFFFFFF : f.id > 0x7FF) ||
          f.error()) {
        r.status = Status::kInvalidArgument;
        break;
      }
      InProcessHub::Slot& s = hub_.ring_[hub_.head_ % cap];
      s.frame = f;
      s.frame.t_rx_ns = static_cast<std::int64_t>(hub_.head_);  // logical time: the frame's index
      s.sender = id_;
      ++hub_.head_;
      ++r.count;
    }
  }
  c_.tx_frames += r.count;
  c_.tx_dropped += frames.size() - r.count;
  if (r.count > 0) hub_.cv_.notify_all();
  return r;
}

BusStatus InProcessBus::status() const noexcept {
  BusStatus s;
  s.state = BusState::kErrorActive;
  s.fd_enabled = hub_.fd_;
  return s;
}

BusCounters InProcessBus::counters() const noexcept { return c_; }

Status InProcessBus::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return Status::kInvalidArgument;
  nfilters_ = filters.size();
  for (std::size_t i = 0; i < filters.size(); ++i) filters_[i] = filters[i];
  return Status::kOk;
}

void InProcessBus::set_restart_policy(const RestartPolicy&) noexcept {}

bool InProcessBus::wait_readable(std::int64_t timeout_ns) noexcept {
  std::unique_lock<std::mutex> lk(hub_.mu_);
  auto pred = [&] {
    for (std::uint64_t i = cursor_; i < hub_.head_; ++i) {
      const InProcessHub::Slot& s = hub_.ring_[i % hub_.ring_.size()];
      if (s.sender != id_ && passes(s.frame)) return true;
    }
    return false;
  };
  return hub_.cv_.wait_for(lk, std::chrono::nanoseconds(timeout_ns < 0 ? 0 : timeout_ns), pred);
}

void InProcessBusPairs::add(const std::string& bus_name, const std::string& master_name,
                            const std::string& robot_name) {
  hubs_.push_back(std::make_unique<InProcessHub>(bus_name, 4096, false));
  master_.push_back(hubs_.back()->attach(master_name));
  robot_.push_back(hubs_.back()->attach(robot_name));
  master_ptrs_.push_back(master_.back().get());
  robot_ptrs_.push_back(robot_.back().get());
}

}  // namespace stride::drivers
