#pragma once
/// @file
/// One CAN frame, classic or FD, as every `CanBus` reads and writes it.
/// The layout follows Linux `struct canfd_frame` (id, len, flags, 64 data
/// bytes) so that SocketCAN I/O is a copy, plus a receive timestamp.
/// Real-time safe: trivially copyable, no heap.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace stride::drivers {

/// Maximum payload of a classic CAN frame, bytes.
inline constexpr std::size_t kClassicMaxLen = 8;
/// Maximum payload of a CAN FD frame, bytes.
inline constexpr std::size_t kFdMaxLen = 64;

/// Frame flag bits (CanFrame::flags).
enum CanFrameFlags : std::uint8_t {
  kFlagExtended = 1u << 0,  ///< 29-bit identifier (else 11-bit)
  kFlagFd = 1u << 1,        ///< CAN FD frame (len up to 64)
  kFlagBrs = 1u << 2,       ///< CAN FD bit-rate switch
  kFlagRtr = 1u << 3,       ///< remote transmission request (classic only)
  kFlagError = 1u << 4,     ///< an error frame (only if a bus is asked to deliver them)
};

/// A CAN or CAN FD frame. `id` is the bare 11- or 29-bit identifier (no flag bits).
struct CanFrame {
  std::uint32_t id = 0;    ///< 11-bit (standard) or 29-bit (kFlagExtended) identifier
  std::uint8_t len = 0;    ///< payload bytes: 0..8 classic, FD: 0..8,12,16,20,24,32,48,64
  std::uint8_t flags = 0;  ///< CanFrameFlags
  std::uint8_t reserved0 = 0;
  std::uint8_t reserved1 = 0;
  /// Receive timestamp, ns, on the bus implementation's clock (CLOCK_MONOTONIC for
  /// SocketCAN and the user-space virtual bus; modelled time for logical buses).
  /// 0 on frames to be written. Not part of a frame's identity (see same_frame()).
  std::int64_t t_rx_ns = 0;
  std::array<std::uint8_t, kFdMaxLen> data{};

  [[nodiscard]] constexpr bool extended() const noexcept { return (flags & kFlagExtended) != 0; }
  [[nodiscard]] constexpr bool fd() const noexcept { return (flags & kFlagFd) != 0; }
  [[nodiscard]] constexpr bool rtr() const noexcept { return (flags & kFlagRtr) != 0; }
  [[nodiscard]] constexpr bool error() const noexcept { return (flags & kFlagError) != 0; }
};
static_assert(std::is_trivially_copyable_v<CanFrame>);
static_assert(sizeof(CanFrame) == 80);

/// True when a and b carry the same identifier, flags, length and payload bytes
/// (timestamps and reserved bytes ignored). Real-time safe.
[[nodiscard]] inline bool same_frame(const CanFrame& a, const CanFrame& b) noexcept {
  return a.id == b.id && a.len == b.len && a.flags == b.flags &&
         std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

/// True when `len` is a valid payload length for a classic (fd=false) or FD frame.
[[nodiscard]] constexpr bool valid_len(std::size_t len, bool fd) noexcept {
  if (!fd) return len <= kClassicMaxLen;
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

}  // namespace stride::drivers
