#include "stride/simhost/fault_bus.h"

#include <array>

namespace stride::simhost {

using namespace stride::drivers;

namespace {
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
double unit(std::uint64_t x) { return double(x >> 11) * (1.0 / 9007199254740992.0); }
}  // namespace

FaultyBus::FaultyBus(CanBus& inner, std::function<double()> now_s, std::uint64_t seed)
    : inner_(inner), now_s_(std::move(now_s)), seed_(seed) {}

void FaultyBus::set_faults(const BusFaults& f) {
  if (f.bus_off && !faults_.bus_off) ++bus_off_events_;
  faults_ = f;
}

bool FaultyBus::mangle(CanFrame& f, std::uint64_t dir, double* extra_delay_s) {
  const std::uint64_t r = splitmix64(seed_ ^ splitmix64(++seq_ * 2 + dir));
  *extra_delay_s = 0.0;
  if (faults_.loss_rate > 0 && unit(r) < faults_.loss_rate) {
    ++extra_.lost;
    return false;
  }
  // Bits flipped on the wire: the CRC fails, an error frame follows, the sender tries
  // again; every failed try costs retransmit_s; after retry_limit retries it gives up.
  std::uint64_t x = splitmix64(r);
  if (faults_.corrupt_rate > 0) {
    int failed = 0;
    while (unit(x) < faults_.corrupt_rate) {
      ++failed;
      ++extra_.error_frames;
      if (failed > can_.retry_limit) {
        ++extra_.lost;
        return false;
      }
      x = splitmix64(x ^ 0x5851F42D4C957F2Dull);
    }
    *extra_delay_s = failed * can_.retransmit_s;
  }
  // Corruption the CRC does not catch: delivered with one data bit flipped.
  const std::uint64_t u = splitmix64(r ^ 0xD1B54A32D192ED03ull);
  if (faults_.undetected_rate > 0 && f.len > 0 && unit(u) < faults_.undetected_rate) {
    const std::uint64_t bit = splitmix64(u) % (8u * f.len);
    f.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    ++extra_.rx_corrupted;
  }
  return true;
}

IoResult FaultyBus::read(std::span<CanFrame> out) noexcept {
  const double now = now_s_();
  // Drain the inner bus into the held queue (mangled on the way).
  std::array<CanFrame, 64> buf;
  for (int guard = 0; guard < 64; ++guard) {
    const IoResult r = inner_.read(buf);
    for (std::uint32_t i = 0; i < r.count; ++i) {
      if (faults_.bus_off) {
        ++extra_.lost;
        continue;
      }
      CanFrame f = buf[i];
      double retry_s = 0.0;
      if (mangle(f, 0, &retry_s)) rx_held_.push_back(Held{now + faults_.delay_s + retry_s, f});
    }
    if (r.count < buf.size()) break;
  }
  // Release what is due (tx too: frames the nodes sent with a delay).
  while (!tx_held_.empty() && tx_held_.front().due_s <= now) {
    (void)inner_.write(std::span<const CanFrame>(&tx_held_.front().frame, 1));
    tx_held_.pop_front();
  }
  IoResult res;
  while (res.count < out.size() && !rx_held_.empty() && rx_held_.front().due_s <= now) {
    out[res.count++] = rx_held_.front().frame;
    rx_held_.pop_front();
  }
  if (faults_.bus_off) res.events |= kEventBusOff;
  return res;
}

IoResult FaultyBus::write(std::span<const CanFrame> frames) noexcept {
  IoResult res;
  if (faults_.bus_off) {
    extra_.tx_dropped += frames.size();
    res.status = Status::kFault;
    return res;
  }
  const double now = now_s_();
  for (const CanFrame& in : frames) {
    CanFrame f = in;
    ++res.count;
    double retry_s = 0.0;
    if (!mangle(f, 1, &retry_s)) continue;
    if (faults_.delay_s > 0 || retry_s > 0 || !tx_held_.empty()) {
      tx_held_.push_back(Held{now + faults_.delay_s + retry_s, f});
    } else {
      (void)inner_.write(std::span<const CanFrame>(&f, 1));
    }
  }
  return res;
}

BusStatus FaultyBus::status() const noexcept {
  BusStatus s = inner_.status();
  if (faults_.bus_off) s.state = BusState::kBusOff;
  return s;
}

BusCounters FaultyBus::counters() const noexcept {
  BusCounters c = inner_.counters();
  c.lost += extra_.lost;
  c.error_frames += extra_.error_frames;
  c.rx_corrupted += extra_.rx_corrupted;
  c.tx_dropped += extra_.tx_dropped;
  c.bus_off_events += bus_off_events_;
  return c;
}

}  // namespace stride::simhost
