#pragma once
/// @file
/// The node-to-bus map: which CAN bus each Stride node sits on, and each bus's
/// bit rate. The default lives here (constexpr) and in drivers/config/bus_map.json
/// (the configuration file firmware, simhost and stride-busload read; a test
/// checks the two agree). Loading a file: bus_map_io.h (not RT-safe).
/// Everything in this header is RT-safe (constexpr / plain data).

#include <array>
#include <cstdint>

#include "stride/drivers/protocol.h"

namespace stride::drivers {

inline constexpr int kMaxBuses = core::model::kMaxCanBuses;

/// One bus.
struct BusSpec {
  std::array<char, 16> name{};          ///< interface name, e.g. "can0" (NUL-terminated)
  std::uint32_t bitrate_bps = 1000000;  ///< nominal (arbitration) bit rate
  bool fd = false;                      ///< CAN FD frames allowed
  std::uint32_t data_bitrate_bps = 0;   ///< FD data-phase bit rate (0 = same as nominal)
};

/// The map. bus_of_node is indexed by proto::node_index() (kAllNodes order).
struct BusMap {
  int num_buses = 0;
  std::array<BusSpec, kMaxBuses> buses{};
  std::array<std::int8_t, proto::kNumNodes> bus_of_node{};
  double cycle_rate_Hz = 400.0;  ///< SYNC rate

  /// Bus index of a node id, or -1 when unknown.
  [[nodiscard]] constexpr int bus_of(std::uint8_t node) const noexcept {
    const int i = proto::node_index(node);
    return i < 0 ? -1 : bus_of_node[static_cast<std::size_t>(i)];
  }
};

namespace detail {
constexpr BusSpec make_bus(const char* n, std::uint32_t bps) {
  BusSpec b{};
  for (std::size_t i = 0; n[i] != 0 && i + 1 < b.name.size(); ++i) b.name[i] = n[i];
  b.bitrate_bps = bps;
  return b;
}
}  // namespace detail

/// The default map: four classic 1 Mbit/s buses, each <= 50 % worst-case load
/// at 400 Hz (stride-busload; PROTOCOL.md has the table):
///   can0: IMU, L hip z (3), R hip z (7)
///   can1: L hip x (1), L hip y (2), L knee (4), L foot pitch (10)
///   can2: R hip x (5), R hip y (6), R knee (8), R foot pitch (12)
///   can3: L foot roll (9), R foot roll (11), L foot sensor, R foot sensor
constexpr BusMap default_bus_map() {
  BusMap m{};
  m.num_buses = 4;
  m.buses[0] = detail::make_bus("can0", 1000000);
  m.buses[1] = detail::make_bus("can1", 1000000);
  m.buses[2] = detail::make_bus("can2", 1000000);
  m.buses[3] = detail::make_bus("can3", 1000000);
  //             node: 1  2  3  4  5  6  7  8  9 10 11 12 IMU FL FR
  m.bus_of_node = {1, 1, 0, 1, 2, 2, 0, 2, 3, 1, 3, 2, 0, 3, 3};
  m.cycle_rate_Hz = 400.0;
  return m;
}

}  // namespace stride::drivers
