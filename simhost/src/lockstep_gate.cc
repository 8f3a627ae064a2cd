#include "stride/simhost/lockstep_gate.h"

#include <array>

#include "stride/drivers/protocol.h"

namespace stride::simhost {

using namespace stride::drivers;

namespace {
bool is_sync(const CanFrame& f) { return f.id == proto::kCobSync && f.flags == 0; }
bool is_stop_all(const CanFrame& f) {
  const auto stop = static_cast<std::uint8_t>(proto::NmtCommand::kStop);
  const auto reset = static_cast<std::uint8_t>(proto::NmtCommand::kResetNode);
  return f.id == proto::kCobNmt && f.len == 2 && f.flags == 0 && f.data[1] == 0 &&
         (f.data[0] == stop || f.data[0] == reset);
}
}  // namespace

void GateBus::pump() {
  std::array<CanFrame, 64> buf;
  for (int guard = 0; guard < 1024; ++guard) {
    const IoResult r = inner_.read(buf);
    for (std::uint32_t i = 0; i < r.count; ++i) {
      held_.push_back(buf[i]);
      if (is_sync(buf[i])) ++syncs_held_;
    }
    if (r.count < buf.size()) break;
  }
}

bool GateBus::holds_master_stop() const {
  if (syncs_held_ > 0) return false;
  for (const CanFrame& f : held_)
    if (is_stop_all(f)) return true;
  return false;
}

std::size_t GateBus::count_to_sync() const {
  std::size_t n = 0;
  for (const CanFrame& f : held_) {
    ++n;
    if (is_sync(f)) return n;
  }
  return n;  // no SYNC: everything
}

IoResult GateBus::read(std::span<CanFrame> out) noexcept {
  IoResult r;
  while (release_ > 0 && r.count < out.size()) {
    const CanFrame& f = held_.front();
    if (is_sync(f)) --syncs_held_;
    out[r.count++] = f;
    held_.pop_front();
    --release_;
  }
  return r;
}

LockstepGate::LockstepGate(std::span<CanBus* const> raw_buses) {
  for (CanBus* b : raw_buses) {
    raw_.push_back(b);
    gates_.push_back(std::make_unique<GateBus>(*b));
    ptrs_.push_back(gates_.back().get());
  }
}

bool LockstepGate::wait_and_pump(std::int64_t timeout_ns) {
  bool any = false;
  // Wait on the last bus that does not hold its SYNC yet (a master writes bus after bus,
  // SYNC last: one wake-up per cycle is the usual case).
  CanBus* wait_on = raw_.empty() ? nullptr : raw_.back();
  for (std::size_t b = gates_.size(); b-- > 0;)
    if (!gates_[b]->holds_sync()) {
      wait_on = raw_[b];
      break;
    }
  if (wait_on != nullptr) any = wait_on->wait_readable(timeout_ns);
  for (auto& g : gates_) g->pump();
  return any;
}

bool LockstepGate::cycle_ready() const {
  if (gates_.empty()) return false;
  for (const auto& g : gates_)
    if (!g->holds_sync()) return false;
  return true;
}

bool LockstepGate::master_stopped() const {
  if (gates_.empty()) return false;
  for (const auto& g : gates_)
    if (!g->holds_master_stop()) return false;
  return true;
}

void LockstepGate::release_cycle() {
  for (auto& g : gates_) g->release_cycle();
}

void LockstepGate::release_all() {
  for (auto& g : gates_) g->release_all();
}

}  // namespace stride::simhost
