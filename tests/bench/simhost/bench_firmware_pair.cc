// Real-time factor of lockstep with the FIRMWARE CYCLE in the same process:
// the firmware stack of assembly.h (FirmwareCycle + CanRobotIo + the core stand chain on the
// embedded tables: what stride-firmware runs), simhost's SimSession (emulated nodes + Simbody
// World), four in-process CAN buses, one thread (one core): per period the firmware
// reads the answers, computes and writes commands + SYNC; the session answers and
// integrates. Counters:
//   sim_s      simulated seconds per iteration (after the hoist)
//   rtf_wall   simulated / wall time     (noisy on this shared 2-core machine)
//   rtf_cpu    simulated / CPU time of the thread (firmware + simulator together)
//   fw_us_cpu  CPU time of the firmware's cycle per period [us]
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/config.h"
#include "stride/firmware/cycle.h"
#include "stride/simhost/session.h"

namespace fw = stride::firmware;
namespace drv = stride::drivers;
namespace sh = stride::simhost;

namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void BM_LockstepFirmwareInProcess(benchmark::State& state) {
  auto r = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
  if (!r.config) {
    state.SkipWithError(r.error.message().c_str());
    return;
  }
  const fw::FirmwareConfig cfg = *r.config;
  sh::Scenario sc;
  sc.name = "bench_firmware_stand";
  sc.duration_s = 5.0;
  const drv::BusMap map = drv::default_bus_map();
  double sim = 0, wall = 0, cpu = 0, fw_cpu = 0;
  std::int64_t periods = 0;
  for (auto _ : state) {
    drv::InProcessBusPairs buses;
    for (const fw::BusConfig& b : cfg.buses) buses.add(b.name);
    sh::SimSession session(sc, map, buses.robot());
    fw::FirmwareStack stack;
    fw::StackOptions opt;
    opt.tables = &fw::FirmwareStack::shared_tables();
    if (stack.configure(cfg, buses.master(), opt) != stride::core::Status::kOk ||
        stack.activate(0) != stride::core::Status::kOk) {
      state.SkipWithError(("firmware set-up refused: " + stack.error()).c_str());
      return;
    }
    fw::FirmwareCycle& cycle = stack.cycle();
    fw::CycleTiming timing;
    const double w0 = wall_s(), c0 = sh::thread_cpu_seconds();
    std::int64_t t_ns = 0;
    while (!session.finished()) {
      const double f0 = sh::thread_cpu_seconds();
      cycle.cycle(t_ns, timing);
      fw_cpu += sh::thread_cpu_seconds() - f0;
      session.poll();
      session.advance_period();
      t_ns += cfg.period_ns;
      ++periods;
      if (t_ns > 20'000'000'000) break;  // never released from the hoist
    }
    wall += wall_s() - w0;
    cpu += sh::thread_cpu_seconds() - c0;
    const sh::Summary s = session.summary();
    sim += s.duration_s;
    if (s.fell) state.SkipWithError("the robot fell");
    if (cycle.mode() != fw::Mode::kStand) state.SkipWithError("the firmware is not in stand at the end");
  }
  state.counters["sim_s"] = sim / double(state.iterations());
  state.counters["rtf_wall"] = sim / wall;
  state.counters["rtf_cpu"] = sim / cpu;
  state.counters["fw_us_cpu"] = 1e6 * fw_cpu / double(periods);
}
BENCHMARK(BM_LockstepFirmwareInProcess)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
