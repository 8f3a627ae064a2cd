// stride-pointmass: DEVELOPMENT STAND-IN, NOT THE ROBOT. The point-mass walker of
// tools/pointmass (LIPM CoM + ideal point feet, 400 Hz) stepped by the core gait
// (core/gait) with the real ICS coordinator (core/policy) on the embedded tables. It gives the walking
// experiments' plots (Figs 2, 4, 5, 7 style) and the push sweep their shape while the
// firmware has no walking controller; every output says "point-mass stand-in".
// Pushes are velocity changes J / m applied at once (not 0.1 s forces on a body).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/pointmass/walker.h"
#include "stride/tables/blobs.h"

namespace cp = stride::core::policy;
using stride::core::Status;

int main(int argc, char** argv) {
  CLI::App app{
      "stride-pointmass: the point-mass walker + ICS coordinator (a development stand-in, not the robot)"};
  double duration = 10.0, push_J = 0.0, push_dir = 90.0, push_delay = 0.2, push_t = -1.0, fig4_after = 0.05;
  int push_liftoff = 5, every = 1;
  std::string vdes_sched = "0:0.56", out_dir;
  bool quiet = false;
  app.add_option("--duration", duration, "simulated time [s]");
  app.add_option("--vdes", vdes_sched, "v_des schedule \"t0:v0,t1:v1,...\" [s:m/s]");
  app.add_option("--push-impulse", push_J, "push impulse [N s] (0: none), applied as dv = J/m");
  app.add_option("--push-dir", push_dir, "push direction [deg], 0 = forward, 90 = left");
  app.add_option("--push-liftoff", push_liftoff, "push after the n-th left lift-off ...");
  app.add_option("--push-delay", push_delay, "... this long after it [s]");
  app.add_option("--push-t", push_t, "or at this time [s] (>= 0 overrides the lift-off trigger)");
  app.add_option("--fig4-after", fig4_after,
                 "dump the coordinator's t_td search this long after the push [s]");
  app.add_option("--trace-every", every, "trace row every N cycles (0: none)");
  app.add_option("-o,--out", out_dir, "output folder (trace.csv, summary.json, fig4.csv)");
  app.add_flag("-q,--quiet", quiet, "no summary on stdout");
  CLI11_PARSE(app, argc, argv);

  std::vector<std::pair<double, double>> sched;
  {
    std::stringstream ss(vdes_sched);
    std::string item;
    while (std::getline(ss, item, ',')) {
      const auto k = item.find(':');
      if (k == std::string::npos) {
        std::fprintf(stderr, "stride-pointmass: bad --vdes item \"%s\"\n", item.c_str());
        return 2;
      }
      sched.emplace_back(std::stod(item.substr(0, k)), std::stod(item.substr(k + 1)));
    }
  }
  cp::PolicyTables walking;
  cp::StandingTables standing;
  cp::AssemblyReport rep;
  if (cp::assemble_policy_tables(stride::tables::embedded_blobs(), &walking, &standing, &rep) !=
      Status::kOk) {
    std::fprintf(stderr, "stride-pointmass: the embedded walking tables are incomplete\n");
    return 3;
  }
  static cp::Coordinator coord;  // large: keep it off the stack
  if (cp::Coordinator::build(walking, cp::CoordinatorConfig{}, &coord) != Status::kOk) {
    std::fprintf(stderr, "stride-pointmass: coordinator did not build\n");
    return 3;
  }
  auto walker = std::make_unique<stride::pointmass::PointMassWalker>(coord);
  auto& w = *walker;
  const double m = coord.config().mass_kg;
  int left_liftoffs = 0;
  double push_at = push_t >= 0.0 ? push_t : -1.0, pushed_t = -1.0;
  bool pushed = false, fig4_done = false;
  std::size_t lo_seen = 0;
  std::string trace;
  trace.reserve(1 << 20);
  trace +=
      "t_s,phase,stance,c_x_m,c_y_m,cdot_x_mps,cdot_y_mps,stance_x_m,stance_y_m,swing_x_m,swing_y_m,swing_z_"
      "m,"
      "t_decision_s,x_td_m,y_td_m,v_des_mps,v_sag,v_cor,v_swx,v_swy,v_swz\n";
  std::string fig4;
  double v_des = sched.front().second;
  std::size_t si = 0;
  long cyc = 0;
  while (w.s.t_s < duration && !w.s.fallen) {
    while (si < sched.size() && sched[si].first <= w.s.t_s + 1e-9) v_des = sched[si++].second;
    w.v_des_mps = v_des;
    if (!w.step()) break;
    ++cyc;
    // Left lift-off: the left foot leaves the ground (the stance is then the right foot).
    while (lo_seen < w.liftoff_times.size()) {
      if (w.s.stance == cp::Side::kRight) {
        ++left_liftoffs;
        if (push_t < 0.0 && push_J > 0.0 && left_liftoffs == push_liftoff)
          push_at = w.liftoff_times[lo_seen] + push_delay;
      }
      ++lo_seen;
    }
    if (push_J > 0.0 && !pushed && push_at >= 0.0 && w.s.t_s >= push_at - 1e-9) {
      const double a = push_dir * M_PI / 180.0, dv = push_J / m;
      w.push(dv * std::cos(a), dv * std::sin(a));
      pushed = true;
      pushed_t = w.s.t_s;
    }
    if (pushed && !fig4_done && w.s.t_s >= pushed_t + fig4_after && w.s.phase == cp::Phase::kSingleSupport &&
        w.out().num_samples > 0) {
      fig4 = "t_td_s,total,sagittal,coronal,swing_x,swing_y,swing_z,x_td_m,y_td_m\n";
      char b[256];
      for (int k = 0; k < w.out().num_samples; ++k) {
        std::snprintf(b, sizeof b, "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f\n", w.out().t_s[k],
                      w.out().total_value[k], w.out().v_sagittal[k], w.out().v_coronal[k],
                      w.out().v_swing_x[k], w.out().v_swing_y[k], w.out().v_swing_z[k],
                      w.out().x_td_star_m[k], w.out().y_td_star_m[k]);
        fig4 += b;
      }
      fig4_done = true;
    }
    if (every > 0 && cyc % every == 0) {
      char b[512];
      std::snprintf(b, sizeof b,
                    "%.4f,%d,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.3f,%.5g,%.5g,%."
                    "5g,%.5g,%.5g\n",
                    w.s.t_s, static_cast<int>(w.s.phase), static_cast<int>(w.s.stance), w.s.c_w[0],
                    w.s.c_w[1], w.s.cdot_w[0], w.s.cdot_w[1], w.s.stance_w()[0], w.s.stance_w()[1],
                    w.s.swing_w()[0], w.s.swing_w()[1], w.s.swing_w()[2], w.out().t_decision_s,
                    w.out().x_td_m, w.out().y_td_m, v_des, w.out().values.sagittal, w.out().values.coronal,
                    w.out().values.swing_x, w.out().values.swing_y, w.out().values.swing_z);
      trace += b;
    }
  }
  nlohmann::json j;
  j["backend"] =
      "point-mass stand-in (tools/pointmass walker + core/gait + core/policy coordinator), NOT the robot";
  j["fell"] = w.s.fallen;
  j["t_end_s"] = w.s.t_s;
  j["steps"] = w.s.steps;
  j["touchdown_times_s"] = w.touchdown_times;
  j["touchdown_cx_m"] = w.touchdown_cx;
  j["liftoff_times_s"] = w.liftoff_times;
  j["step_width_m"] = w.step_width;
  j["pushed"] = pushed;
  j["push_t_s"] = pushed_t;
  j["push_impulse_Ns"] = push_J;
  j["push_dir_deg"] = push_dir;
  j["out_of_range_cycles"] = w.out_of_range_cycles;
  j["num_sagittal_tables"] = coord.num_sagittal();
  std::vector<double> vt;
  for (int i = 0; i < coord.num_sagittal(); ++i) vt.push_back(coord.sagittal_v_des(i));
  j["sagittal_v_des_mps"] = vt;
  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    std::ofstream(out_dir + "/summary.json") << j.dump(2) << "\n";
    if (every > 0) std::ofstream(out_dir + "/trace.csv") << trace;
    if (!fig4.empty()) std::ofstream(out_dir + "/fig4.csv") << fig4;
  }
  if (!quiet) std::printf("%s\n", j.dump().c_str());
  return 0;
}
