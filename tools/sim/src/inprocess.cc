#include "stride/sim/inprocess.h"

#include <chrono>
#include <memory>
#include <vector>

#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/can_robot_io.h"
#include "stride/sim/stand_pd.h"

namespace stride::sim {

using namespace stride::drivers;
using simhost::CommandSpec;
using simhost::SimSession;
using simhost::thread_cpu_seconds;

Summary run_lockstep_in_process(const Scenario& scenario, const SessionOptions& options,
                                Controller controller, const BusMap& map, std::string* summary_json) {
  if (!controller) controller = [](const firmware::Measurements& m, double) { return stand_pd(m); };
  InProcessBusPairs buses;
  for (int b = 0; b < map.num_buses; ++b) buses.add(map.buses[b].name.data(), "master", "sim");
  const std::vector<CanBus*>& master_ptrs = buses.master();
  const std::vector<CanBus*>& sim_ptrs = buses.robot();
  // Identity calibration, the drives' clip and safe damping, a 3-SYNC command timeout.
  const firmware::FirmwareConfig cfg = firmware::master_config_for(map, 300.0, 20.0, 3);
  firmware::CanRobotIo master;
  if (master.configure(cfg, master_ptrs) != core::Status::kOk) return Summary{};
  SimSession session(scenario, map, sim_ptrs, options);
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_seconds();
  firmware::Measurements meas;
  firmware::ActuatorCommands cmd;
  bool started = false;
  std::int64_t cycle = 0;
  while (!session.finished()) {
    for (const CommandSpec& c : session.take_due_commands()) {
      if (c.kind == CommandSpec::Kind::kStart) {
        // Drive configuration and NMT start, then the torque-enable handshake.
        if (!started) started = master.activate() == core::Status::kOk;
        cmd.torque_enable = started;
        cmd.damping = false;
      } else if (c.kind == CommandSpec::Kind::kStop) {
        cmd.torque_enable = false;
        cmd.damping = true;  // the drives damp on their own
      }
    }
    const std::int64_t now_ns = cycle * cfg.period_ns;
    master.read(now_ns, meas);
    cmd.tau_Nm = controller(meas, session.world().time_s());
    master.write(now_ns, cmd);
    session.poll();
    session.advance_period();
    ++cycle;
    if (!session.released() && session.clock_s() > scenario.initial.hold_max_s + 1.0) break;
  }
  session.set_wall_time(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                        thread_cpu_seconds() - cpu0);
  session.close_log();
  if (summary_json != nullptr) *summary_json = session.summary_json();
  return session.summary();
}

}  // namespace stride::sim
