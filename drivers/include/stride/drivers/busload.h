#pragma once
/// @file
/// Worst-case bus load of a node-to-bus map: every cyclic frame at the cycle
/// rate with its worst-case stuffed length (frame_timing.h), plus the
/// event-driven traffic at its bounded worst-case rate (heartbeats at their
/// period, EMCY at their inhibit time, one NMT and one e-stop per second).
/// Not RT-safe (returns vectors); used by stride-busload and its test.

#include <string>
#include <vector>

#include "stride/drivers/bus_map.h"

namespace stride::drivers {

struct BusLoadOptions {
  double heartbeat_Hz = 1000.0 / proto::kHeartbeatPeriod_ms;  ///< per node
  double emcy_max_Hz = 10.0;                                  ///< per node: EMCY inhibit time 100 ms
  double nmt_Hz = 1.0;                                        ///< master NMT frames, worst case
  double estop_Hz = 1.0;                                      ///< e-stop frames, worst case
};

struct BusLoadItem {
  std::string what;  ///< e.g. "JOINT_STATE L_KNEE"
  double rate_Hz = 0.0;
  std::uint32_t bits = 0;  ///< worst-case bits per frame (incl. intermission)
  double bits_per_s = 0.0;
};

struct BusLoad {
  int bus = 0;
  std::string name;
  std::uint32_t bitrate_bps = 0;
  double bits_per_s = 0.0;
  double load = 0.0;  ///< fraction of the bit rate, worst case
  double cyclic_bits_per_cycle = 0.0;
  int nodes = 0;
  std::vector<BusLoadItem> items;
};

/// Worst-case load of every bus of `map`.
std::vector<BusLoad> compute_bus_load(const BusMap& map, const BusLoadOptions& opt = {});

}  // namespace stride::drivers
