// Real-time factor of the simulator. Counters:
//   sim_s      simulated seconds per iteration
//   rtf_wall   simulated / wall time     (noisy on this shared 2-core machine)
//   rtf_cpu    simulated / CPU time of the simulator thread
// The master is the firmware's CAN master (CanRobotIo) driven by simhost's simple PD
// standing controller (stand_pd.h), a stand-in for the firmware cycle.
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "stride/core/model/robot_indices.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/drivers/virtual_bus.h"
#include "stride/firmware/can_robot_io.h"
#include "stride/sim/inprocess.h"
#include "stride/sim/stand_pd.h"
#include "stride/simhost/nodes.h"
#include "stride/simhost/plant.h"
#include "stride/simhost/plant_world.h"
#include "stride/simhost/session.h"
#include "stride/simhost/world.h"
#include "stride/tables/constants.h"

using namespace stride;
using namespace stride::simhost;
using namespace stride::sim;

namespace {

Scenario standing(double duration_s) {
  Scenario sc;
  sc.name = "bench_stand";
  sc.duration_s = duration_s;
  sc.commands.push_back({0.0, CommandSpec::Kind::kStart, 0.0});
  return sc;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Physics alone: one control period (5 steps of 0.5 ms) per iteration, standing PD on truth.
void BM_WorldPeriod(benchmark::State& state) {
  World w;
  std::array<double, 12> tau{};
  std::int64_t periods = 0;
  const double c0 = thread_cpu_seconds();
  for (auto _ : state) {
    w.set_actuator_torques(tau);
    w.advance(stride::tables::kControlPeriod_s);
    benchmark::DoNotOptimize(w.truth().t_s);
    if (++periods % 100 == 0) w.reset_standing();  // before the unpowered robot falls
  }
  const double sim = double(periods) * stride::tables::kControlPeriod_s;
  state.counters["steps_per_s_cpu"] = double(periods) * 5.0 / (thread_cpu_seconds() - c0);
  state.counters["rtf_cpu"] = sim / (thread_cpu_seconds() - c0);
}
BENCHMARK(BM_WorldPeriod)->Unit(benchmark::kMicrosecond);

// Lockstep in one process: master + PD + in-process buses + emulated nodes + physics.
void BM_LockstepInProcess(benchmark::State& state) {
  const Scenario sc = standing(5.0);
  double sim = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    const Summary s = run_lockstep_in_process(sc, {});
    sim += s.duration_s;
    wall += s.wall_s;
    cpu += s.cpu_s;
    if (s.fell) state.SkipWithError("the robot fell");
  }
  state.counters["sim_s"] = sim / double(state.iterations());
  state.counters["rtf_wall"] = sim / wall;
  state.counters["rtf_cpu"] = sim / cpu;
}
BENCHMARK(BM_LockstepInProcess)->Unit(benchmark::kMillisecond)->Iterations(3);

// The shipped `realistic` profile (simhost/plants/realistic.json): rigid feet, body
// errors, a torso payload, friction, hard stops, the drive servo, sensor noise and bias.
const Plant& realistic_plant() {
  static const Plant p = [] {
    Plant q;
    std::string err;
    if (!load_plant("realistic", q, &err)) {
      std::fprintf(stderr, "bench_simhost: %s\n", err.c_str());
      std::abort();
    }
    return q;
  }();
  return p;
}

WorldConfig bench_world(int which) {
  WorldConfig c;
  if (which != 0) apply_plant_to_world(realistic_plant(), 1, &c);
  return c;
}
NodeOptions bench_nodes(int which) {
  NodeOptions no;
  if (which != 0) {
    no.sensors = realistic_plant().sensors;
    no.actuators = realistic_plant().actuators;
    no.seed = 1;
  }
  return no;
}
const char* bench_world_name(int which) { return which == 0 ? "ideal" : "realistic"; }

// Physics alone for the ideal (0) and the realistic (1) world, side by side.
void BM_WorldPeriodPlant(benchmark::State& state) {
  World w(bench_world(int(state.range(0))));
  const auto q_ref = World::standing_q(0.3);
  std::int64_t periods = 0;
  const double c0 = thread_cpu_seconds();
  for (auto _ : state) {
    std::array<double, 12> tau{};
    const GroundTruth& g = w.truth();
    for (int a = 0; a < 8; ++a) {  // joint PD on truth: stands, so the contact works as in a run
      const int u = stride::core::model::u_of_actuator(a);
      const bool yaw = a == 2 || a == 6;  // the hip yaw's small inertia takes small gains
      tau[a] = (yaw ? 30.0 : 800.0) * (q_ref[u + 1] - g.q[u + 1]) - (yaw ? 1.0 : 40.0) * g.u[u];
    }
    w.set_actuator_torques(tau);
    w.advance(stride::tables::kControlPeriod_s);
    if (++periods % 400 == 0) w.reset_standing();
  }
  const double sim = double(periods) * stride::tables::kControlPeriod_s;
  state.SetLabel(bench_world_name(int(state.range(0))));
  state.counters["rtf_cpu"] = sim / (thread_cpu_seconds() - c0);
}
BENCHMARK(BM_WorldPeriodPlant)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Lockstep in one process on a given plant: master (CanRobotIo + stand PD) + four
// in-process buses + the emulated nodes (sensors, drive servos) + physics, standing 5 s;
// the ideal (0) and the realistic (1) plant side by side, several repetitions each (interleaved by
// --benchmark_enable_random_interleaving, medians by --benchmark_repetitions).
void BM_LockstepPlant(benchmark::State& state) {
  const drivers::BusMap map = drivers::default_bus_map();
  const double duration_s = 5.0;
  double sim = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    drivers::InProcessBusPairs buses;
    for (int b = 0; b < map.num_buses; ++b) buses.add(map.buses[b].name.data(), "master", "sim");
    const std::vector<drivers::CanBus*>& master_ptrs = buses.master();
    const std::vector<drivers::CanBus*>& sim_ptrs = buses.robot();
    const firmware::FirmwareConfig cfg = firmware::master_config_for(map, 300.0, 20.0, 3);
    firmware::CanRobotIo master;
    World world(bench_world(int(state.range(0))));
    NodeEmulator nodes(world, map, sim_ptrs, bench_nodes(int(state.range(0))));
    nodes.boot();
    if (master.configure(cfg, master_ptrs) != core::Status::kOk || master.activate() != core::Status::kOk) {
      state.SkipWithError("master configuration failed");
      return;
    }
    firmware::Measurements meas;
    firmware::ActuatorCommands cmd;
    cmd.torque_enable = true;
    const double w0 = now_s(), c0 = thread_cpu_seconds();
    const std::int64_t periods = std::llround(duration_s / stride::tables::kControlPeriod_s);
    bool torque_phase = false;
    std::int64_t k = 0, advanced = 0;
    for (; advanced < periods && k < periods + 4000; ++k) {
      master.read(k * 2500000, meas);
      cmd.tau_Nm = stand_pd(meas);
      master.write(k * 2500000, cmd);
      nodes.poll();
      if (!torque_phase) {  // on the hoist until every leg drive is in torque mode
        torque_phase = true;
        for (int j = 0; j < 8; ++j)
          torque_phase = torque_phase && nodes.drive_state(j) == drivers::proto::DriveState::kTorque;
        if (!torque_phase) continue;
      }
      nodes.advance_period();
      ++advanced;
    }
    wall += now_s() - w0;
    cpu += thread_cpu_seconds() - c0;
    sim += double(advanced) * stride::tables::kControlPeriod_s;
    if (world.truth().p_W_torso_com_m[2] < 0.6) state.SkipWithError("the robot fell");
    if (advanced < periods) state.SkipWithError("the drives never reached torque mode");
  }
  state.SetLabel(bench_world_name(int(state.range(0))));
  state.counters["sim_s"] = sim / double(state.iterations());
  state.counters["rtf_wall"] = sim / wall;
  state.counters["rtf_cpu"] = sim / cpu;
}
BENCHMARK(BM_LockstepPlant)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

// Lockstep over the user-space virtual bus between two processes: the child is the
// master (CanRobotIo + PD), the parent the simulator (SimSession), 4 buses.
int runMaster(const std::string& prefix, const drivers::BusMap& map, double duration_s) {
  std::vector<std::unique_ptr<drivers::VirtualBus>> buses;
  std::vector<drivers::CanBus*> ptrs;
  for (int b = 0; b < map.num_buses; ++b) {
    std::string err;
    auto bus = drivers::VirtualBus::attach(prefix + map.buses[b].name.data(), "master", &err, 5000);
    if (!bus) return 10;
    ptrs.push_back(bus.get());
    buses.push_back(std::move(bus));
  }
  const firmware::FirmwareConfig cfg = firmware::master_config_for(map, 300.0, 20.0, 3);
  firmware::CanRobotIo m;
  if (m.configure(cfg, ptrs) != core::Status::kOk || m.activate() != core::Status::kOk) return 11;
  firmware::Measurements meas;
  firmware::ActuatorCommands cmd;
  cmd.torque_enable = true;
  const long cycles = static_cast<long>(duration_s / stride::tables::kControlPeriod_s) + 400;
  for (long k = 0; k < cycles; ++k) {
    // Wait (bounded) until every node answered the last SYNC: the lockstep handshake.
    (void)m.wait_step(50'000'000);
    m.read(k * 2500000, meas);
    cmd.tau_Nm = stand_pd(meas);
    m.write(k * 2500000, cmd);
  }
  return 0;
}

void BM_LockstepVirtualBus(benchmark::State& state) {
  const drivers::BusMap map = drivers::default_bus_map();
  const double duration_s = 5.0;
  double sim = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    const std::string prefix = "bench" + std::to_string(::getpid()) + "-";
    std::vector<std::unique_ptr<drivers::VirtualBus>> buses;
    std::vector<drivers::CanBus*> ptrs;
    for (int b = 0; b < map.num_buses; ++b) {
      drivers::VirtualBusConfig vc;
      vc.timing = drivers::VirtualBusConfig::Timing::kLogical;
      std::string err;
      auto bus = drivers::VirtualBus::create(prefix + map.buses[b].name.data(), vc, "sim", &err);
      if (!bus) {
        state.SkipWithError(("virtual bus: " + err).c_str());
        return;
      }
      ptrs.push_back(bus.get());
      buses.push_back(std::move(bus));
    }
    const pid_t child = ::fork();
    if (child == 0) ::_exit(runMaster(prefix, map, duration_s));
    SimSession session(standing(duration_s), map, ptrs, {});
    const double w0 = now_s(), c0 = thread_cpu_seconds();
    double last_sync = w0;
    while (!session.finished()) {
      const int periods = session.poll();
      if (periods > 0) {
        last_sync = now_s();
        for (int spin = 0; spin < 40 && !session.nodes().sync_seen_on_all_buses(); ++spin) {
          (void)ptrs[0]->wait_readable(50000);
          (void)session.poll();
        }
        for (int i = 0; i < periods && !session.finished(); ++i) session.advance_period();
        continue;
      }
      if (now_s() - last_sync > 5.0) break;
      (void)ptrs[0]->wait_readable(1000000);  // returns at the next frame; 1 ms cap
    }
    const double w = now_s() - w0, c = thread_cpu_seconds() - c0;
    ::kill(child, SIGTERM);
    int st = 0;
    ::waitpid(child, &st, 0);
    for (int b = 0; b < map.num_buses; ++b) drivers::VirtualBus::unlink(prefix + map.buses[b].name.data());
    const Summary s = session.summary();
    if (s.fell) state.SkipWithError("the robot fell");
    if (s.duration_s < duration_s - 1e-6) state.SkipWithError("the master stopped answering");
    sim += s.duration_s;
    wall += w;
    cpu += c;
  }
  state.counters["sim_s"] = sim / double(state.iterations());
  state.counters["rtf_wall"] = sim / wall;
  state.counters["rtf_cpu_sim"] = sim / cpu;
}
BENCHMARK(BM_LockstepVirtualBus)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
