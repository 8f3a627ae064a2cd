// stride-demo: the walking demo that tools/run executes. It runs the real chain
// that exists - the firmware cycle against the simulated robot over the CAN layer
// (in-process buses, lockstep) - and prints what it did. While the firmware has no
// walking controller wired (walk mode is its posture-hold adapter), the demo is
// standing balance under pushes, and it says so; the walking scenario
// (scenarios/demo_walk.json) runs with --walk for whoever wires the walk mode.
#include <cmath>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

int main(int argc, char** argv) {
  CLI::App app{"stride-demo: the firmware drives the simulated robot over CAN and says what happened"};
  std::string scenario_path, out_dir = "build/experiments/demo";
  bool walk = false;
  app.add_option("scenario", scenario_path, "scenario JSON (default: the stand demo, or the walk demo with --walk)");
  app.add_flag("--walk", walk, "run the walking demo scenario even though walk mode is an adapter");
  app.add_option("-o,--out", out_dir, "output folder (summary.json, trace.csv)");
  CLI11_PARSE(app, argc, argv);
  const std::string dir = std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/";
  if (scenario_path.empty()) scenario_path = dir + (walk ? "demo_walk.json" : "demo_stand.json");

  sh::Scenario sc;
  std::string err;
  if (!sh::loadScenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 2;
  }
  ex::RunOptions opt;
  opt.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  opt.stand = ex::StandKind::kPolicy;
  opt.trace_every = 4;
  std::printf("stride-demo: scenario %s (%s)\n", sc.name.c_str(), scenario_path.c_str());
  std::printf("  chain: stride-firmware cycle (CanRobotIo + FirmwareCycle + supervisor) <-> 4 in-process CAN buses\n"
              "         <-> simhost's emulated drives/IMU/feet <-> Simbody robot, lockstep at 400 Hz\n");
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 3;
  }
  std::printf("  stand controller: %s\n  walk controller:  %s\n", r.stand_controller.c_str(), r.walk_controller.c_str());
  if (r.walk_is_adapter)
    std::printf("  WALKING IS NOT RUN: the firmware's walk mode is still an adapter (the ICS coordinator is not\n"
                "  wired into the firmware yet), so this demo is standing balance under pushes.\n");
  std::printf("  firmware entered stand at t = %.3f s (after preflight and the torque-enable handshake)\n",
              r.first_stand_s);
  for (const auto& p : r.sim.pushes) {
    const double f = std::hypot(p.force_W_N[0], p.force_W_N[1]);
    std::printf("  push at t = %.2f s: %.1f N s, direction %.0f deg (%s)\n", p.t_start_s, f * p.duration_s,
                std::atan2(p.force_W_N[1], p.force_W_N[0]) * 180.0 / M_PI, p.trigger.c_str());
  }
  std::printf("  simulated %.2f s in %.2f s wall (%.1fx real time); %llu frames to the nodes, %llu back\n",
              r.sim.duration_s, r.wall_s, r.wall_s > 0 ? r.sim.duration_s / r.wall_s : 0.0,
              static_cast<unsigned long long>(r.sim.frames_rx), static_cast<unsigned long long>(r.sim.frames_tx));
  std::printf("  result: %s; final mode %s%s%s; feet moved at most %.3f m (%s)\n",
              r.sim.fell ? ("FELL (" + r.sim.fall_reason + ")").c_str() : "stayed up", r.final_mode.c_str(),
              r.tripped ? ", supervisor trip: " : "", r.trip_reason.c_str(), r.max_foot_move_m,
              r.stepped ? "a foot moved or lifted" : "no step");
  std::printf("  final CoM velocity (%.3f, %.3f) m/s\n", r.final_vcom_mps[0], r.final_vcom_mps[1]);
  if (!r.walk_is_adapter)
    std::printf("  mean forward speed %.3f m/s over [%.1f, %.1f] s\n", r.sim.mean_speed_mps, r.sim.speed_window_s[0],
                r.sim.speed_window_s[1]);
  if (!ex::write_outputs(out_dir, sc, opt, r, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 4;
  }
  std::printf("  wrote %s/summary.json and trace.csv\n", out_dir.c_str());
  return (r.sim.fell || r.tripped) ? 1 : 0;
}
