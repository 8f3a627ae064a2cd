#pragma once
// A minimal node-side emulation of every Stride node on one bus, for driver
// tests and benchmarks without the simulator: the drives' protocol state is the
// shared DriveNode (drivers/drive_node.h: NMT, configure ack, the torque-enable
// handshake, synchronous commands, command timeout, e-stop), their EMCYs are sent,
// and the cyclic TPDOs come from a deterministic toy joint model (no physics).
// Not RT code.

#include <array>
#include <cstdint>
#include <vector>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/can_bus.h"
#include "stride/drivers/drive_node.h"
#include "stride/drivers/protocol.h"

namespace stride::drivers::test {

class EchoNodes {
 public:
  /// Emulates the nodes of `map` that sit on bus `bus_index`.
  EchoNodes(const BusMap& map, int bus_index, CanBus& bus);
  /// Sends the boot-up heartbeats.
  void boot();
  /// Reads everything pending and answers. Returns frames handled.
  int poll();

  struct Joint {
    std::uint8_t node = 0;
    double q_rad = 0.0, qd_radps = 0.0, tau_Nm = 0.0;
    DriveNode drive;
  };
  std::vector<Joint> joints;
  bool has_imu = false;
  std::array<bool, 2> has_foot{};
  proto::NmtState nmt = proto::NmtState::kPreOperational;
  proto::CodecCounters codec{};
  std::uint64_t syncs = 0;

 private:
  void on_sync(std::uint8_t counter);
  void emcy(std::uint8_t node, const DriveEmcy& e, proto::DriveState state);
  void out(const CanFrame& f) { tx_.push_back(f); }
  CanBus& bus_;
  std::vector<CanFrame> tx_;
};

}  // namespace stride::drivers::test
