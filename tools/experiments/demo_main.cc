// stride-demo: the walking demo that tools/run executes (via tools/demo). The
// firmware cycle (CanRobotIo + FirmwareCycle + supervisor + the walk mode:
// estimator -> ICS coordinator -> low level) drives the simulated robot over the
// CAN layer (in-process buses, lockstep). Default scenario
// (scenarios/demo_walk.json): stand, start from rest at v_des 0.56, a 30 N s push
// to the left 0.2 s after the 5th left lift-off, v_des 0.25 at 12 s. It prints
// what ran and what happened, and leaves the simulator's log (sim.bin) beside
// its summary for tools/render (tools/demo draws the picture). --stand runs the
// standing-balance demo instead.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

/// CoM x displacement over [t0, t1] / its length from the trace; NAN if not covered.
double window_speed(const ex::RunResult& r, double t0, double t1) {
  const ex::TraceRow* a = nullptr;
  const ex::TraceRow* b = nullptr;
  for (const ex::TraceRow& row : r.trace) {
    if (a == nullptr && row.t_s >= t0 - 1e-9) a = &row;
    if (row.t_s <= t1 + 1e-9) b = &row;
  }
  if (a == nullptr || b == nullptr || b->t_s - a->t_s < 0.5 * (t1 - t0)) return NAN;
  return (b->com_m[0] - a->com_m[0]) / (b->t_s - a->t_s);
}

int touchdowns_between(const ex::RunResult& r, double t0, double t1) {
  int n = 0;
  for (const ex::WalkEvent& e : r.walk_events)
    if (e.touchdown && e.t_s > t0 && e.t_s <= t1) ++n;
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stride-demo: the firmware walks the simulated robot over CAN and says what happened"};
  std::string scenario_path, out_dir = "build/experiments/demo";
  bool stand = false;
  app.add_option("scenario", scenario_path, "scenario JSON (default: scenarios/demo_walk.json)");
  app.add_flag("--stand", stand, "run the standing-balance demo (scenarios/demo_stand.json) instead");
  app.add_option("-o,--out", out_dir,
                 "output folder (summary.json, trace.csv, sim.bin: the simulator's log)");
  CLI11_PARSE(app, argc, argv);
  const std::string dir = std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/";
  if (scenario_path.empty()) scenario_path = dir + (stand ? "demo_stand.json" : "demo_walk.json");

  sh::Scenario sc;
  std::string err;
  if (!sh::load_scenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 2;
  }
  ex::RunOptions opt;
  opt.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  opt.stand = ex::StandKind::kPolicy;
  opt.trace_every = 4;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  opt.sim_log = out_dir + "/sim.bin";
  std::printf("stride-demo: scenario %s (%s)\n", sc.name.c_str(), scenario_path.c_str());
  std::printf(
      "  chain: stride-firmware cycle (CanRobotIo + FirmwareCycle + supervisor) <-> 4 in-process CAN buses\n"
      "         <-> simhost's emulated drives/IMU/feet <-> Simbody robot, lockstep at 400 Hz\n");
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 3;
  }
  std::printf("  stand controller: %s%s\n  walk controller:  %s%s\n", r.stand_controller.c_str(),
              r.stand_is_adapter ? " [ADAPTER]" : "", r.walk_controller.c_str(),
              r.walk_is_adapter ? " [ADAPTER]" : "");
  std::printf("  firmware entered stand at clock %.3f s (after preflight and the torque-enable handshake)\n",
              r.first_stand_s);
  // Commands and what followed them.
  double t_walk = -1.0;
  for (const auto& c : sc.commands) {
    if (c.kind == sh::CommandSpec::Kind::kStart) {
      if (t_walk < 0.0) t_walk = c.t_s;
      std::printf("  t = %5.2f s: start walking\n", c.t_s);
    } else if (c.kind == sh::CommandSpec::Kind::kStop) {
      std::printf("  t = %5.2f s: stop\n", c.t_s);
    } else {
      std::printf("  t = %5.2f s: v_des %.2f m/s\n", c.t_s, c.v_des_mps);
    }
  }
  double first_lo = -1.0;
  for (const ex::WalkEvent& e : r.walk_events)
    if (!e.touchdown) {
      first_lo = e.t_s;
      break;
    }
  if (first_lo >= 0.0) std::printf("  first lift-off at t = %.3f s\n", first_lo);
  double t_push = -1.0;
  for (const auto& p : r.sim.pushes) {
    const double f = std::hypot(p.force_W_N[0], p.force_W_N[1]);
    if (t_push < 0.0) t_push = p.t_start_s;
    std::printf("  push at t = %.3f s: %.1f N s over %.2f s, direction %.0f deg (0 forward, 90 left) (%s)\n",
                p.t_start_s, f * p.duration_s, p.duration_s,
                std::atan2(p.force_W_N[1], p.force_W_N[0]) * 180.0 / M_PI, p.trigger.c_str());
  }
  // Speeds: before the push, and over the last 2 s of every v_des segment.
  std::vector<std::pair<double, double>> segs;  // (t_start, v_des)
  for (const auto& c : sc.commands)
    if (c.kind == sh::CommandSpec::Kind::kVdes) segs.push_back({c.t_s, c.v_des_mps});
  const double t_end = r.t_end_s;
  if (t_push > 0.0 && t_walk >= 0.0 && t_push - 2.0 > t_walk)
    std::printf("  mean forward speed %.3f m/s over the 2 s before the push\n",
                window_speed(r, t_push - 2.0, t_push));
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const double t1 = i + 1 < segs.size() ? segs[i + 1].first : t_end;
    if (t1 - segs[i].first < 2.5 || t_walk < 0.0) continue;
    const double v = window_speed(r, t1 - 2.0, t1);
    std::printf(
        "  v_des %.2f m/s (from t = %.1f s): mean forward speed %.3f m/s over [%.1f, %.1f] s (%+.1f %%)\n",
        segs[i].second, segs[i].first, v, t1 - 2.0, t1, 100.0 * (v / segs[i].second - 1.0));
  }
  if (t_walk >= 0.0)
    std::printf("  touchdowns: %d in all%s\n", touchdowns_between(r, 0.0, 1e9),
                t_push > 0.0
                    ? (", " + std::to_string(touchdowns_between(r, t_push, 1e9)) + " after the push").c_str()
                    : "");
  std::printf("  simulated %.2f s in %.2f s wall (%.1fx real time); %llu frames to the nodes, %llu back\n",
              r.sim.duration_s, r.wall_s, r.wall_s > 0 ? r.sim.duration_s / r.wall_s : 0.0,
              static_cast<unsigned long long>(r.sim.frames_rx),
              static_cast<unsigned long long>(r.sim.frames_tx));
  const bool ok = !r.sim.fell && !r.tripped;
  std::printf(
      "  result: %s; final mode %s%s%s\n",
      r.sim.fell
          ? ("FELL at t = " + std::to_string(r.sim.fall_time_s) + " s (" + r.sim.fall_reason + ")").c_str()
          : (t_push > 0.0 ? "stayed up through the push" : "stayed up"),
      r.final_mode.c_str(), r.tripped ? ", supervisor trip: " : "", r.trip_reason.c_str());
  if (t_walk < 0.0)
    std::printf("  standing: feet moved at most %.3f m (%s); final CoM velocity (%.3f, %.3f) m/s\n",
                r.max_foot_move_m, r.stepped ? "a foot moved or lifted" : "no step", r.final_vcom_mps[0],
                r.final_vcom_mps[1]);
  if (!ex::write_outputs(out_dir, sc, opt, r, &err)) {
    std::fprintf(stderr, "stride-demo: %s\n", err.c_str());
    return 4;
  }
  std::printf("  wrote %s/summary.json, trace.csv and sim.bin (plots: tools/experiments/walking all)\n",
              out_dir.c_str());
  return ok ? 0 : 1;
}
