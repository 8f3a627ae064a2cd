#pragma once
// The firmware stack (assembly.h: FirmwareCycle + CanRobotIo + the core stand chain with
// its CoM-PD) and simhost's SimSession (Simbody robot + emulated nodes + FaultyBus) in
// one process, in lockstep over in-process CAN buses: the firmware writes commands +
// SYNC, the session polls and advances one period, the firmware reads the answers.
// The firmware's own endpoints are FaultyBuses too (a fault of its controller, bus-off).
// Used by the supervisor-cause and graded-fault tests.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/config.h"
#include "stride/firmware/cycle.h"
#include "stride/simhost/fault_bus.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"

namespace stride::test {

struct SimRig {
  explicit SimRig(const std::string& scenario_json) {
    namespace fw = stride::firmware;
    namespace drv = stride::drivers;
    namespace sh = stride::simhost;
    auto r = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
    if (!r.config) std::abort();
    cfg = *r.config;
    // simhost's nodes send heartbeats only while the world advances, and the world waits on the
    // hoist until every drive is in torque: before torque enable only the boot-up heartbeat exists.
    // Accept it for preflight here (the robot's nodes beat from power-on; reported to simhost).
    cfg.limits.heartbeat_timeout_ns = 10'000'000'000;
    std::string err;
    if (!sh::parse_scenario(scenario_json, "test", sc, &err)) {
      ADD_FAILURE() << err;
      std::abort();
    }
    const drv::BusMap map = drv::default_bus_map();
    for (int b = 0; b < map.num_buses; ++b) {
      buses.add(cfg.buses[b].name);
      fw_fault.push_back(std::make_unique<sh::FaultyBus>(
          buses.master(b), [this] { return t_s(); }, 7 + b));
      fw_buses.push_back(fw_fault.back().get());
    }
    session = std::make_unique<sh::SimSession>(sc, map, buses.robot());
    // Stand mode: the core chain with its CoM-PD in place of the standing policies.
    fw::StackOptions opt;
    opt.stand = fw::StandKind::kCorePd;
    opt.tables = &fw::FirmwareStack::shared_tables();
    if (stack.configure(cfg, fw_buses, opt) != stride::core::Status::kOk ||
        stack.activate(0) != stride::core::Status::kOk) {
      ADD_FAILURE() << stack.error();
      std::abort();
    }
  }
  [[nodiscard]] double t_s() const { return static_cast<double>(t_ns) * 1e-9; }
  /// One lockstep period.
  void period() {
    cycle.cycle(t_ns, timing);
    session->poll();
    session->advance_period();
    t_ns += cfg.period_ns;
  }
  /// Runs until safe stop or `max_s` of firmware time; returns the cycle count at the trip (0 if none).
  std::uint64_t run_until_safe_stop(double max_s) {
    while (t_s() < max_s) {
      period();
      if (cycle.mode() == stride::firmware::Mode::kSafeStop) return cycle.cycles();
    }
    return 0;
  }
  /// The simulator's end of bus `b` (to put frames on the wire as a node would).
  [[nodiscard]] stride::drivers::CanBus& sim_bus(int b) { return buses.robot(b); }

  stride::firmware::FirmwareConfig cfg;
  stride::simhost::Scenario sc;
  stride::drivers::InProcessBusPairs buses;
  std::vector<std::unique_ptr<stride::simhost::FaultyBus>> fw_fault;
  std::vector<stride::drivers::CanBus*> fw_buses;
  std::unique_ptr<stride::simhost::SimSession> session;
  stride::firmware::FirmwareStack stack;
  stride::firmware::FirmwareCycle& cycle = stack.cycle();
  stride::firmware::CanRobotIo& io = stack.io();
  stride::firmware::CycleTiming timing;
  std::int64_t t_ns = 0;
};

}  // namespace stride::test
