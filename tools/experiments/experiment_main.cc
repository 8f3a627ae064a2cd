// stride-experiment: one experiment run, the firmware against the simulated robot
// over in-process CAN in lockstep (runner.h). Writes <out>/summary.json and
// <out>/trace.csv. The Python runners in tools/experiments/ call it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

int main(int argc, char** argv) {
  CLI::App app{"stride-experiment: firmware <-> CAN <-> simulated robot, lockstep, one run"};
  std::string scenario_path, out_dir, stand = "policy";
  ex::RunOptions opt;
  opt.firmware_config = STRIDE_FW_DEFAULT_CONFIG;
  double push_impulse = NAN, push_dir = 0.0, push_t = 2.0, push_duration = 0.1, duration = NAN;
  bool quiet = false;
  int push_liftoff = 0;
  double push_delay = 0.0;
  std::string vdes, plant_name;
  app.add_option("-s,--scenario", scenario_path, "scenario JSON (simhost/README.md)")->required();
  app.add_option("-o,--out", out_dir,
                 "output folder (summary.json, trace.csv); empty: print the summary only");
  app.add_option("-c,--config", opt.firmware_config, "firmware configuration");
  app.add_option("--stand", stand, "stand controller: policy (standing tables), core-pd, posture")
      ->check(CLI::IsMember({"policy", "core-pd", "posture"}));
  app.add_option("--trace-every", opt.trace_every, "trace row every N periods (0: none)");
  app.add_option("--push-impulse", push_impulse,
                 "replace the scenario's pushes by one push of this impulse [N s]");
  app.add_option("--push-dir", push_dir, "... direction [deg], 0 = +x forward, 90 = +y left");
  app.add_option("--push-t", push_t, "... start time [s]");
  app.add_option("--push-duration", push_duration, "... duration [s]");
  app.add_option(
      "--push-liftoff", push_liftoff,
      "with --push-impulse: push --push-delay after the N-th left lift-off (instead of at --push-t)");
  app.add_option("--push-delay", push_delay, "... delay after that lift-off [s]");
  app.add_option("--vdes", vdes, "replace the scenario's v_des commands: t:v[,t:v...] (s, m/s)");
  app.add_option("--end-after-push", opt.end_after_push_s,
                 "end the run this long after the first push started [s]");
  app.add_option(
      "--fig4-after-push", opt.fig4_after_push_s,
      "keep the coordinator's t_td search of the first single-support cycle this long after the push "
      "(<out>/fig4.csv)");
  app.add_option("--duration", duration, "override the scenario's duration [s]");
  app.add_option("--plant", plant_name,
                 "plant profile NAME (simhost/plants) or FILE: replaces the scenario's plant");
  app.add_option("--log", opt.sim_log, "the simulator's binary log (frames + ground truth; tools/simlog)")
      ->each([&](const std::string&) { opt.sim_log_frames = true; });
  std::string planner;
  app.add_option("--planner", planner, "walk mode's step planner, replaces the configuration's walk.planner")
      ->check(CLI::IsMember({"ics", "dcm"}));
  app.add_flag("-q,--quiet", quiet, "no summary on stdout");
  CLI11_PARSE(app, argc, argv);
  if (!planner.empty())
    opt.planner =
        planner == "dcm" ? stride::firmware::WalkPlanner::kDcm : stride::firmware::WalkPlanner::kIcs;
  opt.stand = stand == "policy"    ? ex::StandKind::kPolicy
              : stand == "core-pd" ? ex::StandKind::kCorePd
                                   : ex::StandKind::kPosture;
  sh::Scenario sc;
  std::string err;
  if (!sh::load_scenario(scenario_path, sc, &err)) {
    std::fprintf(stderr, "stride-experiment: %s\n", err.c_str());
    return 2;
  }
  if (!plant_name.empty() && !sh::load_plant(plant_name, sc.plant, &err)) {
    std::fprintf(stderr, "stride-experiment: --plant: %s\n", err.c_str());
    return 2;
  }
  if (!std::isnan(duration)) sc.duration_s = duration;
  if (!std::isnan(push_impulse)) {
    sc.pushes.clear();
    sh::PushSpec p;
    p.t_s = push_t;
    if (push_liftoff > 0) {
      p.at_phase = true;
      p.event = sh::GaitEvent::kLeftLiftoff;
      p.occurrence = push_liftoff;
      p.delay_s = push_delay;
    }
    p.duration_s = push_duration;
    const double f = push_impulse / push_duration, a = push_dir * M_PI / 180.0;
    p.force_W_N = {f * std::cos(a), f * std::sin(a), 0.0};
    sc.pushes.push_back(p);
  }
  if (!vdes.empty()) {
    std::vector<sh::CommandSpec> cmds;
    for (const sh::CommandSpec& c : sc.commands)
      if (c.kind != sh::CommandSpec::Kind::kVdes) cmds.push_back(c);
    std::size_t pos = 0;
    while (pos < vdes.size()) {
      std::size_t end = vdes.find(',', pos);
      if (end == std::string::npos) end = vdes.size();
      const std::string item = vdes.substr(pos, end - pos);
      const std::size_t colon = item.find(':');
      if (colon == std::string::npos) {
        std::fprintf(stderr, "stride-experiment: --vdes wants t:v[,t:v...], got '%s'\n", item.c_str());
        return 2;
      }
      sh::CommandSpec c;
      c.kind = sh::CommandSpec::Kind::kVdes;
      c.t_s = std::stod(item.substr(0, colon));
      c.v_des_mps = std::stod(item.substr(colon + 1));
      cmds.push_back(c);
      pos = end + 1;
    }
    std::stable_sort(cmds.begin(), cmds.end(),
                     [](const sh::CommandSpec& a, const sh::CommandSpec& b) { return a.t_s < b.t_s; });
    sc.commands = cmds;
  }
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    std::fprintf(stderr, "stride-experiment: %s\n", err.c_str());
    return 3;
  }
  if (!out_dir.empty() && !ex::write_outputs(out_dir, sc, opt, r, &err)) {
    std::fprintf(stderr, "stride-experiment: %s\n", err.c_str());
    return 4;
  }
  if (!quiet) std::printf("%s\n", ex::summary_json(sc, opt, r).c_str());
  return 0;
}
