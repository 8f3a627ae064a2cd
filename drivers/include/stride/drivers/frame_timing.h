#pragma once
/// @file
/// How long a CAN frame occupies the bus, in bit times: the exact length of a
/// given classic frame (with its real stuff bits and CRC-15), and the
/// worst-case length for a payload size (Davis et al. 2007 bound, classic;
/// an equivalent bound for CAN FD). Both include the 3-bit intermission.
/// Used by the user-space virtual bus (timing) and stride-busload (budget).
/// RT-safe: pure functions.

#include <cstdint>

#include "stride/drivers/can_frame.h"

namespace stride::drivers {

/// Exact bit count of a classic frame on the wire, stuff bits included, plus
/// the 3-bit intermission. For FD frames this returns worst_case_bits().
[[nodiscard]] std::uint32_t exact_frame_bits(const CanFrame& f) noexcept;

/// Worst-case bit count of a classic frame with `len` data bytes (0..8):
/// standard id: 8 len + 47 + floor((34 + 8 len - 1) / 4); extended: 8 len + 67 +
/// floor((54 + 8 len - 1) / 4). 8 bytes, standard: 135.
[[nodiscard]] constexpr std::uint32_t worst_case_classic_bits(std::uint32_t len, bool extended) noexcept {
  return extended ? 8 * len + 67 + (54 + 8 * len - 1) / 4 : 8 * len + 47 + (34 + 8 * len - 1) / 4;
}

/// Bus time of a frame, ns, at the given nominal and (FD, BRS) data bit rates:
/// exact for classic frames, worst case for FD.
[[nodiscard]] std::int64_t frame_time_ns(const CanFrame& f, std::uint32_t bitrate_bps,
                                         std::uint32_t data_bitrate_bps) noexcept;

/// Worst-case bus time of an FD frame with `len` data bytes, ns: arbitration
/// and trailer at the nominal rate, the data phase at the data rate when brs.
[[nodiscard]] double worst_case_fd_time_ns(std::uint32_t len, bool extended, bool brs,
                                           std::uint32_t bitrate_bps,
                                           std::uint32_t data_bitrate_bps) noexcept;

}  // namespace stride::drivers
