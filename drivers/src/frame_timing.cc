// Bit-exact classic CAN frame length (stuffing + CRC-15) and worst-case bounds.
#include "stride/drivers/frame_timing.h"

namespace stride::drivers {
namespace {

/// Collects the stuffed part of a frame (SOF .. CRC) bit by bit and counts stuff bits.
struct Stuffer {
  std::uint32_t bits = 0;  // bits emitted including stuff bits
  int run = 0;             // length of the current run of equal bits (incl. stuff bits)
  int last = -1;
  std::uint16_t crc = 0;  // CRC-15/CAN accumulator
  bool crc_on = true;

  void raw(int b) noexcept {  // a bit on the wire (data or stuff), updates the run
    ++bits;
    if (b == last) {
      ++run;
    } else {
      last = b;
      run = 1;
    }
  }
  void bit(int b) noexcept {
    if (crc_on) {
      const int nxt = b ^ ((crc >> 14) & 1);
      crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFF);
      if (nxt) crc ^= 0x4599;
    }
    raw(b);
    if (run == 5) raw(1 - b);  // stuff bit of opposite polarity
  }
  void field(std::uint32_t v, int n) noexcept {
    for (int i = n - 1; i >= 0; --i) bit(static_cast<int>((v >> i) & 1u));
  }
};

}  // namespace

std::uint32_t exact_frame_bits(const CanFrame& f) noexcept {
  const std::uint32_t len = f.len > 8 ? 8 : f.len;
  if (f.fd()) return worst_case_classic_bits(len, f.extended());  // not used for FD timing
  Stuffer s;
  s.bit(0);  // SOF
  if (!f.extended()) {
    s.field(f.id & 0x7FF, 11);
    s.bit(f.rtr() ? 1 : 0);  // RTR
    s.bit(0);                // IDE
    s.bit(0);                // r0
  } else {
    s.field((f.id >> 18) & 0x7FF, 11);
    s.bit(1);  // SRR
    s.bit(1);  // IDE
    s.field(f.id & 0x3FFFF, 18);
    s.bit(f.rtr() ? 1 : 0);  // RTR
    s.bit(0);                // r1
    s.bit(0);                // r0
  }
  s.field(len, 4);
  if (!f.rtr())
    for (std::uint32_t i = 0; i < len; ++i) s.field(f.data[i], 8);
  s.crc_on = false;
  const std::uint16_t crc = s.crc;
  s.field(crc, 15);
  // CRC delimiter, ACK slot, ACK delimiter, EOF (7), intermission (3): not stuffed.
  return s.bits + 1 + 1 + 1 + 7 + 3;
}

double worst_case_fd_time_ns(std::uint32_t len, bool extended, bool brs, std::uint32_t bitrate_bps,
                             std::uint32_t data_bitrate_bps) noexcept {
  if (data_bitrate_bps == 0 || !brs) data_bitrate_bps = bitrate_bps;
  // Arbitration phase: SOF, id (11 or 11+SRR+IDE+18), RRS, IDE, FDF, res, BRS; dynamic stuffing.
  const double arb = extended ? 1 + 11 + 2 + 18 + 1 + 1 + 1 + 1 : 1 + 11 + 1 + 1 + 1 + 1 + 1;
  const double arb_stuff = (arb - 1) / 4.0;
  // Data phase: ESI, DLC 4, data, stuff count 4, CRC 17/21 (+ fixed stuff bits), CRC delimiter.
  const double crc = len <= 16 ? 17 : 21;
  const double data_bits = 1 + 4 + 8.0 * len;
  const double data = data_bits + (data_bits - 1) / 4.0 + 4 + 1 + crc + (crc + 4) / 4.0 + 1;
  // Trailer at nominal rate: ACK, ACK delimiter, EOF 7, intermission 3.
  const double trailer = 1 + 1 + 7 + 3;
  return (arb + arb_stuff + trailer) * 1e9 / bitrate_bps + data * 1e9 / data_bitrate_bps;
}

std::int64_t frame_time_ns(const CanFrame& f, std::uint32_t bitrate_bps,
                           std::uint32_t data_bitrate_bps) noexcept {
  if (bitrate_bps == 0) return 0;
  if (f.fd())
    return static_cast<std::int64_t>(
        worst_case_fd_time_ns(f.len, f.extended(), (f.flags & kFlagBrs) != 0, bitrate_bps, data_bitrate_bps));
  return static_cast<std::int64_t>(exact_frame_bits(f)) * 1000000000LL / bitrate_bps;
}

}  // namespace stride::drivers
