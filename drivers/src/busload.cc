// Worst-case bus load of a node-to-bus map (see busload.h).
#include "stride/drivers/busload.h"

#include "stride/drivers/frame_timing.h"
#include "stride/drivers/protocol_signals.h"

namespace stride::drivers {

std::vector<BusLoad> compute_bus_load(const BusMap& map, const BusLoadOptions& opt) {
  using namespace proto;
  std::vector<BusLoad> out;
  for (int b = 0; b < map.num_buses; ++b) {
    BusLoad L;
    L.bus = b;
    L.name = map.buses[static_cast<std::size_t>(b)].name.data();
    L.bitrate_bps = map.buses[static_cast<std::size_t>(b)].bitrate_bps;
    auto add = [&](const std::string& what, double rate, std::uint8_t dlc, bool cyclic) {
      BusLoadItem it;
      it.what = what;
      it.rate_Hz = rate;
      it.bits = worst_case_classic_bits(dlc, false);
      it.bits_per_s = rate * it.bits;
      L.bits_per_s += it.bits_per_s;
      if (cyclic) L.cyclic_bits_per_cycle += it.bits;
      L.items.push_back(it);
    };
    add("SYNC", map.cycle_rate_Hz, dlc_of(MsgKind::kSync), true);
    for (std::uint8_t node : kAllNodes) {
      if (map.bus_of(node) != b) continue;
      ++L.nodes;
      for (const MessageDef& m : kMessages) {
        if (!in_class(m.nodes, node)) continue;
        const std::string what = std::string(m.name) + " " + node_name(node);
        switch (m.kind) {
          case MsgKind::kJointState:
          case MsgKind::kJointCommand:
          case MsgKind::kImuGyro:
          case MsgKind::kImuAccel:
          case MsgKind::kImuQuat:
          case MsgKind::kFootForce:
          case MsgKind::kFootMoment:
            add(what, map.cycle_rate_Hz, m.dlc, true);
            break;
          case MsgKind::kHeartbeat:
            add(what, opt.heartbeat_Hz, m.dlc, false);
            break;
          case MsgKind::kEmcy:
            add(what, opt.emcy_max_Hz, m.dlc, false);
            break;
          default:
            break;  // configuration frames: pre-operational only, no cyclic traffic
        }
      }
    }
    add("NMT", opt.nmt_Hz, dlc_of(MsgKind::kNmt), false);
    add("ESTOP", opt.estop_Hz, dlc_of(MsgKind::kEstop), false);
    L.load = L.bitrate_bps > 0 ? L.bits_per_s / L.bitrate_bps : 0.0;
    out.push_back(std::move(L));
  }
  return out;
}

}  // namespace stride::drivers
