#include "runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/commands.h"
#include "stride/firmware/config.h"
#include "stride/firmware/cycle.h"

namespace stride::experiments {

namespace fw = stride::firmware;
namespace sh = stride::simhost;
namespace dr = stride::drivers;
namespace cp = stride::core::policy;
using stride::core::Status;

namespace {

double norm2(double a, double b) { return std::sqrt(a * a + b * b); }

}  // namespace

bool run(const sh::Scenario& scenario, const RunOptions& opt, RunResult* out, std::string* error) {
  RunResult& r = *out;
  r = RunResult{};
  const fw::ConfigResult loaded = fw::load_config(opt.firmware_config);
  if (!loaded.config) {
    *error = "firmware configuration refused: " + loaded.error.message();
    return false;
  }
  fw::FirmwareConfig cfg = *loaded.config;
  cfg.log_path.clear();
  const dr::BusMap& map = dr::default_bus_map();
  if (static_cast<int>(cfg.buses.size()) != map.num_buses) {
    *error = "firmware configuration has " + std::to_string(cfg.buses.size()) +
             " buses, the simulator's bus map " + std::to_string(map.num_buses);
    return false;
  }

  // In-process CAN: one hub per bus, the firmware's end and the simulator's end.
  dr::InProcessBusPairs buses;
  for (int b = 0; b < map.num_buses; ++b) buses.add(map.buses[b].name.data());
  sh::SessionOptions sim_opt;
  sim_opt.log_path = opt.sim_log;
  sim_opt.log_frames = opt.sim_log_frames;
  sh::SimSession session(scenario, map, buses.robot(), sim_opt);

  // The firmware: the embedded tables, the controllers, the robot I/O and the cycle.
  if (opt.walk) cfg.walk = *opt.walk;
  if (opt.planner) cfg.walk.planner = *opt.planner;
  r.walk_planner = fw::walk_planner_name(cfg.walk.planner);
  fw::StackOptions so;
  so.stand = opt.stand;
  so.coordinator = opt.coordinator;
  so.wrap_walk = opt.wrap_walk;
  so.tables = opt.tables;
  fw::FirmwareStack stack;
  if (stack.configure(cfg, buses.master(), so) != Status::kOk || stack.activate(0) != Status::kOk) {
    *error = "firmware set-up refused: " + stack.error();
    return false;
  }
  fw::FirmwareCycle& cycle = stack.cycle();
  fw::SpscRing<fw::Command>& commands = stack.commands();
  const fw::CoreWalkController* walk = &stack.walk();
  const fw::CoreStandController* core_stand = stack.core_stand();
  r.stand_controller = stack.stand().name();
  r.stand_is_adapter = stack.stand().is_adapter();
  r.walk_controller = walk->name();
  r.walk_is_adapter = walk->is_adapter();

  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = sh::thread_cpu_seconds();
  fw::CycleTiming timing;
  std::int64_t now_ns = 0;
  std::uint64_t seq = 0;
  long period = 0;
  bool have_foot0 = false;
  std::array<std::array<double, 2>, 2> foot0{};
  bool pushed_seen = false;
  fw::Mode last_mode = fw::Mode::kBoot;
  int prev_phase = -1, prev_stance = -1;
  while (!session.finished()) {
    for (const sh::CommandSpec& c : session.take_due_commands()) {
      fw::Command fc;
      fc.seq = ++seq;
      if (c.kind == sh::CommandSpec::Kind::kStart) {
        fc.kind = fw::CommandKind::kStartWalking;
      } else if (c.kind == sh::CommandSpec::Kind::kStop) {
        fc.kind = fw::CommandKind::kStop;
      } else {
        fc.kind = fw::CommandKind::kSetVdes;
        fc.value = c.v_des_mps;
      }
      (void)commands.push(fc);
    }
    if (opt.observer != nullptr) opt.observer->begin();
    cycle.cycle(now_ns, timing);
    if (opt.observer != nullptr) opt.observer->end();
    session.poll();
    session.advance_period();
    now_ns += cfg.period_ns;
    ++period;
    if (cycle.mode() != last_mode) {
      r.mode_changes.push_back({session.clock_s(), fw::to_string(cycle.mode())});
      last_mode = cycle.mode();
    }
    if (cycle.mode() == fw::Mode::kStand && r.first_stand_s < 0.0) r.first_stand_s = session.clock_s();
    if (r.trip_t_s < 0.0 && cycle.supervisor().tripped()) r.trip_t_s = session.world().time_s();
    if (r.controlled_stop_t_s < 0.0 && cycle.supervisor().stop_requested()) {
      const auto& v = cycle.supervisor().stop_cause().verdict;
      r.controlled_stop_t_s = session.world().time_s();
      r.controlled_stop_reason = std::string(stride::core::supervisor::to_string(v.reason)) + " (index " +
                                 std::to_string(v.index) + ", value " + std::to_string(v.value) + ")";
    }
    if (!session.released()) r.hoist_s = session.clock_s();
    if (cycle.mode() == fw::Mode::kPreflight && cycle.last_preflight().tripped()) {
      const auto& v = cycle.last_preflight();
      r.preflight_last = std::string(stride::core::supervisor::to_string(v.reason)) + " index " +
                         std::to_string(v.index) + " value " + std::to_string(v.value);
    }
    if (!session.released()) {
      if (session.clock_s() > scenario.initial.hold_max_s + 1.0) break;
      continue;
    }
    const sh::GroundTruth& g = session.world().truth();
    if (!have_foot0) {
      for (int f = 0; f < 2; ++f) foot0[f] = {g.foot[f].p_W_m[0], g.foot[f].p_W_m[1]};
      have_foot0 = true;
    }
    // "Stepping" is judged from the first push on (from release when there is none).
    if (g.f_W_push_N[0] != 0.0 || g.f_W_push_N[1] != 0.0 || g.f_W_push_N[2] != 0.0) {
      if (!pushed_seen) r.first_push_s = g.t_s;
      pushed_seen = true;
    }
    r.t_end_s = g.t_s;
    if (cycle.mode() == fw::Mode::kWalk) {
      const fw::WalkTelemetry& wt = walk->telemetry();
      const int ph = static_cast<int>(wt.phase), stance_i = static_cast<int>(wt.stance);
      if (prev_phase >= 0 && ph != prev_phase) {
        WalkEvent e{};
        e.t_s = g.t_s;
        e.touchdown = wt.phase == cp::Phase::kDoubleSupport;
        e.foot =
            e.touchdown ? 1 - prev_stance : 1 - stance_i;  // the swing foot that landed / the one that lifted
        e.com_m = g.p_W_com_m;
        e.foot_m = g.foot[e.foot].p_W_m;
        r.walk_events.push_back(e);
      }
      prev_phase = ph;
      prev_stance = stance_i;
      if (opt.fig4_after_push_s >= 0.0 && r.fig4.t_s < 0.0 && pushed_seen &&
          g.t_s >= r.first_push_s + opt.fig4_after_push_s - 1e-9 && wt.phase == cp::Phase::kSingleSupport &&
          wt.out.num_samples > 0) {
        Fig4Cycle& f = r.fig4;
        f.t_s = g.t_s;
        f.time_in_phase_s = wt.time_in_phase_s;
        f.stance = stance_i;
        f.t_decision_s = wt.out.t_decision_s;
        f.x_td_m = wt.out.x_td_m;
        f.y_td_m = wt.out.y_td_m;
        for (int k = 0; k < wt.out.num_samples; ++k) {
          const auto i = static_cast<std::size_t>(k);
          f.samples.push_back({wt.out.t_s[i], wt.out.total_value[i], wt.out.v_sagittal[i],
                               wt.out.v_coronal[i], wt.out.v_swing_x[i], wt.out.v_swing_y[i],
                               wt.out.v_swing_z[i], wt.out.x_td_star_m[i], wt.out.y_td_star_m[i]});
        }
      }
    } else {
      prev_phase = -1;
    }
    const bool after_push = pushed_seen || scenario.pushes.empty();
    for (int f = 0; f < 2; ++f) {
      const double d = norm2(g.foot[f].p_W_m[0] - foot0[f][0], g.foot[f].p_W_m[1] - foot0[f][1]);
      r.max_foot_move_m = std::max(r.max_foot_move_m, d);
      if (after_push && (d > opt.foot_moved_threshold_m || !g.foot[f].in_contact)) r.stepped = true;
    }
    if (opt.trace_every > 0 && period % opt.trace_every == 0) {
      TraceRow row{};
      row.t_s = g.t_s;
      row.mode = static_cast<int>(cycle.mode());
      row.com_m = g.p_W_com_m;
      row.vcom_mps = g.v_W_com_mps;
      row.foot_l_m = g.foot[0].p_W_m;
      row.foot_r_m = g.foot[1].p_W_m;
      row.fz_N = {g.foot[0].f_W_N[2], g.foot[1].f_W_N[2]};
      row.contact = {g.foot[0].in_contact ? 1 : 0, g.foot[1].in_contact ? 1 : 0};
      row.tilt_rad = g.tilt_rad;
      row.push_N = g.f_W_push_N;
      row.vfoot_l_mps = {g.foot[0].v_W_mps[0], g.foot[0].v_W_mps[1]};
      row.vfoot_r_mps = {g.foot[1].v_W_mps[0], g.foot[1].v_W_mps[1]};
      row.omega_T_radps = g.omega_T_radps;
      for (std::size_t a = 0; a < 4; ++a) {
        row.ankle_q_rad[a] = g.ankle_q_rad[a / 2][a % 2];
        row.ankle_u_radps[a] = g.ankle_u_radps[a / 2][a % 2];
        row.ankle_tau_cmd_Nm[a] = g.tau_cmd[8 + a];
        row.ankle_tau_applied_Nm[a] = g.tau_applied[8 + a];
        row.foot_tau_W_Nm[a] = g.foot[a / 2].tau_W_Nm[a % 2];
      }
      row.corners = {g.foot[0].corners_in_contact, g.foot[1].corners_in_contact};
      {
        const auto& qq = g.quat_WT;  // w x y z
        row.yaw_rad =
            std::atan2(2.0 * (qq[0] * qq[3] + qq[1] * qq[2]), 1.0 - 2.0 * (qq[2] * qq[2] + qq[3] * qq[3]));
        for (int j = 0; j < 8; ++j)
          row.q_leg_rad[static_cast<std::size_t>(j)] = g.q[static_cast<std::size_t>(7 + j)];
        row.roll_rad =
            std::atan2(2.0 * (qq[0] * qq[1] + qq[2] * qq[3]), 1.0 - 2.0 * (qq[1] * qq[1] + qq[2] * qq[2]));
        row.pitch_rad = std::asin(std::clamp(2.0 * (qq[0] * qq[2] - qq[3] * qq[1]), -1.0, 1.0));
      }
      if (cycle.mode() == fw::Mode::kWalk) {
        const auto& e = walk->estimate();
        row.est_com_m = {e.com_W_m.x(), e.com_W_m.y(), e.com_W_m.z()};
        row.est_vcom_mps = {e.comdot_W_mps.x(), e.comdot_W_mps.y(), e.comdot_W_mps.z()};
        const fw::WalkTelemetry& wt = walk->telemetry();
        row.walk_phase = static_cast<int>(wt.phase);
        row.walk_stance = static_cast<int>(wt.stance);
        row.t_decision_s = wt.out.t_decision_s;
        row.x_td_m = wt.out.x_td_m;
        row.y_td_m = wt.out.y_td_m;
        row.walk_steps = wt.steps;
        row.sagittal_index = wt.sagittal_index;
        row.tau_x_Nm = wt.out.tau_x_Nm;
        row.tau_y_Nm = wt.out.tau_y_Nm;
        const auto& ll = walk->lowlevel_output();
        row.ll_flags =
            (ll.torque_saturated ? 1 : 0) | (ll.force_infeasible ? 2 : 0) | (ll.yaw_slip_risk ? 4 : 0);
        row.deferred_liftoffs = wt.deferred_liftoffs;
        row.plan_fy_N = {ll.wrench[0].f_W_N.y(), ll.wrench[1].f_W_N.y()};
        row.plan_fz_N = {ll.wrench[0].f_W_N.z(), ll.wrench[1].f_W_N.z()};
        row.plan_tau_Nm = {ll.wrench[0].tau_x_Nm, ll.wrench[0].tau_y_Nm, ll.wrench[1].tau_x_Nm,
                           ll.wrench[1].tau_y_Nm};
        row.f_des_N = {ll.f_des_W_N.x(), ll.f_des_W_N.y()};
        row.n_des_Nm = {ll.n_des_com_W_Nm.x(), ll.n_des_com_W_Nm.y()};
        row.ll_contact =
            (ll.contact[0] ? 1 : 0) | (ll.contact[1] ? 2 : 0) | (ll.held[0] ? 4 : 0) | (ll.held[1] ? 8 : 0);
      } else if (core_stand != nullptr) {
        const auto& e = core_stand->estimate();
        row.est_com_m = {e.com_W_m.x(), e.com_W_m.y(), e.com_W_m.z()};
        row.est_vcom_mps = {e.comdot_W_mps.x(), e.comdot_W_mps.y(), e.comdot_W_mps.z()};
      }
      double tmax = 0.0;
      for (double t : cycle.last_commands().tau_Nm) tmax = std::max(tmax, std::fabs(t));
      row.tau_max_Nm = tmax;
      r.trace.push_back(row);
    }
    if (opt.end_after_push_s >= 0.0 && pushed_seen && g.t_s >= r.first_push_s + opt.end_after_push_s - 1e-9)
      break;
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  session.set_wall_time(r.wall_s, sh::thread_cpu_seconds() - cpu0);
  stack.io().deactivate();
  r.sim = session.summary();
  r.sim_json = session.summary_json();
  r.final_mode = fw::to_string(cycle.mode());
  r.tripped = cycle.supervisor().tripped();
  if (r.tripped) {
    const auto& v = cycle.supervisor().last_trip().verdict;
    r.trip_reason = std::string(stride::core::supervisor::to_string(v.reason)) + " (index " +
                    std::to_string(v.index) + ", value " + std::to_string(v.value) + ")";
  }
  const sh::GroundTruth& g = session.world().truth();
  r.final_vcom_mps = {g.v_W_com_mps[0], g.v_W_com_mps[1]};
  r.recovered = !r.sim.fell && !r.tripped && session.released() &&
                norm2(r.final_vcom_mps[0], r.final_vcom_mps[1]) < 0.1;
  return true;
}

std::string summary_json(const sh::Scenario& scenario, const RunOptions& opt, const RunResult& r) {
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["chain"] =
      "stride-firmware cycle (CanRobotIo, FirmwareCycle, supervisor) <-> in-process CAN buses <-> "
      "simhost emulated nodes + Simbody, lockstep";
  j["stand_kind"] = to_string(opt.stand);
  j["stand_controller"] = r.stand_controller;
  j["stand_is_adapter"] = r.stand_is_adapter;
  j["walk_controller"] = r.walk_controller;
  j["walk_is_adapter"] = r.walk_is_adapter;
  j["walk_planner"] = r.walk_planner;
  j["final_mode"] = r.final_mode;
  j["tripped"] = r.tripped;
  j["trip_reason"] = r.trip_reason;
  j["first_stand_clock_s"] = r.first_stand_s;
  j["hoist_s"] = r.hoist_s;
  j["preflight_last_refusal"] = r.preflight_last;
  nlohmann::json mc = nlohmann::json::array();
  for (const auto& m : r.mode_changes) mc.push_back({{"clock_s", m.first}, {"mode", m.second}});
  j["mode_changes"] = mc;
  j["stepped"] = r.stepped;
  j["max_foot_move_m"] = r.max_foot_move_m;
  j["final_vcom_mps"] = r.final_vcom_mps;
  j["recovered"] = r.recovered;
  j["fell"] = r.sim.fell;
  j["wall_s"] = r.wall_s;
  nlohmann::json pushes = nlohmann::json::array();
  for (const auto& p : r.sim.pushes) {
    const double imp = std::sqrt(p.force_W_N[0] * p.force_W_N[0] + p.force_W_N[1] * p.force_W_N[1] +
                                 p.force_W_N[2] * p.force_W_N[2]) *
                       p.duration_s;
    pushes.push_back({{"t_start_s", p.t_start_s},
                      {"duration_s", p.duration_s},
                      {"force_W_N", p.force_W_N},
                      {"impulse_Ns", imp},
                      {"trigger", p.trigger}});
  }
  j["pushes_applied"] = pushes;
  j["first_push_s"] = r.first_push_s;
  j["t_end_s"] = r.t_end_s;
  j["survived"] = !r.sim.fell && !r.tripped;
  {
    nlohmann::json ev = nlohmann::json::array();
    for (const WalkEvent& e : r.walk_events)
      ev.push_back({{"t_s", e.t_s},
                    {"event", e.touchdown ? "touchdown" : "liftoff"},
                    {"foot", e.foot == 0 ? "l" : "r"},
                    {"com_m", e.com_m},
                    {"foot_m", e.foot_m}});
    j["walk_events"] = ev;
  }
  if (r.fig4.t_s >= 0.0) {
    j["fig4_cycle"] = {{"t_s", r.fig4.t_s},
                       {"time_in_phase_s", r.fig4.time_in_phase_s},
                       {"stance", r.fig4.stance == 0 ? "l" : "r"},
                       {"t_decision_s", r.fig4.t_decision_s},
                       {"x_td_m", r.fig4.x_td_m},
                       {"y_td_m", r.fig4.y_td_m},
                       {"num_samples", r.fig4.samples.size()}};
  }
  j["sim"] = nlohmann::json::parse(r.sim_json, nullptr, false);
  j["plant"] = nlohmann::json::parse(stride::simhost::plant_to_json(scenario.plant));
  return j.dump(2);
}

bool write_outputs(const std::string& dir, const sh::Scenario& scenario, const RunOptions& opt,
                   const RunResult& r, std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    *error = dir + ": " + ec.message();
    return false;
  }
  {
    std::ofstream s(dir + "/summary.json");
    s << summary_json(scenario, opt, r) << "\n";
    if (!s) {
      *error = dir + "/summary.json: write failed";
      return false;
    }
  }
  if (!r.fig4.samples.empty()) {
    std::ofstream f(dir + "/fig4.csv");
    f << "t_td_s,total,sagittal,coronal,swing_x,swing_y,swing_z,x_td_m,y_td_m\n";
    char buf[256];
    for (const ValueSample& v : r.fig4.samples) {
      std::snprintf(buf, sizeof buf, "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f\n", v.t_td_s, v.total,
                    v.sagittal, v.coronal, v.swing_x, v.swing_y, v.swing_z, v.x_td_m, v.y_td_m);
      f << buf;
    }
    if (!f) {
      *error = dir + "/fig4.csv: write failed";
      return false;
    }
  }
  if (opt.trace_every > 0) {
    std::ofstream t(dir + "/trace.csv");
    t << "t_s,mode,com_x_m,com_y_m,com_z_m,vcom_x_mps,vcom_y_mps,vcom_z_mps,foot_l_x_m,foot_l_y_m,foot_l_z_m,"
         "foot_r_x_m,foot_r_y_m,foot_r_z_m,fz_l_N,fz_r_N,contact_l,contact_r,tilt_rad,push_x_N,push_y_N,push_"
         "z_N,"
         "est_com_x_m,est_com_y_m,est_com_z_m,est_vcom_x_mps,est_vcom_y_mps,est_vcom_z_mps,tau_max_Nm,"
         "walk_phase,walk_stance,t_decision_s,x_td_m,y_td_m,walk_steps,sagittal_index,yaw_rad,"
         "q_lhx,q_lhy,q_lhz,q_lk,q_rhx,q_rhy,q_rhz,q_rk,roll_rad,pitch_rad,tau_x_Nm,tau_y_Nm,ll_flags,"
         "deferred_liftoffs,vfoot_l_x_mps,vfoot_l_y_mps,vfoot_r_x_mps,vfoot_r_y_mps,omega_x_radps,omega_y_"
         "radps,"
         "omega_z_radps,plan_fy_l_N,plan_fy_r_N,plan_fz_l_N,plan_fz_r_N,ll_contact,f_des_x_N,f_des_y_N,n_des_"
         "x_Nm,n_des_y_Nm,"
         "ank_q_lr,ank_q_lp,ank_q_rr,ank_q_rp,ank_u_lr,ank_u_lp,ank_u_rr,ank_u_rp,ank_tcmd_lr,ank_tcmd_lp,"
         "ank_tcmd_rr,ank_tcmd_rp,ank_tapp_lr,ank_tapp_lp,ank_tapp_rr,ank_tapp_rp,foot_tau_lx_Nm,foot_tau_ly_"
         "Nm,foot_tau_rx_Nm,foot_tau_ry_Nm,corners_l,corners_r,plan_tau_lx_Nm,plan_tau_ly_Nm,plan_tau_rx_Nm,"
         "plan_tau_ry_Nm\n";
    char buf[1280];
    for (const TraceRow& w : r.trace) {
      std::snprintf(buf, sizeof buf,
                    "%.4f,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.2f,%.2f,%d,%d,%."
                    "5f,%.2f,%.2f,"
                    "%.2f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.2f,%d,%d,%.4f,%.4f,%.4f,%d,%d,%.5f,%.4f,%.4f,%.4f,%"
                    ".4f,%.4f,%.4f,"
                    "%.4f,%.4f,%.5f,%.5f,%.2f,%.2f,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.1f,%.1f,%.1f,%."
                    "1f,%d,%.1f,%.1f,%.1f,%.1f",
                    w.t_s, w.mode, w.com_m[0], w.com_m[1], w.com_m[2], w.vcom_mps[0], w.vcom_mps[1],
                    w.vcom_mps[2], w.foot_l_m[0], w.foot_l_m[1], w.foot_l_m[2], w.foot_r_m[0], w.foot_r_m[1],
                    w.foot_r_m[2], w.fz_N[0], w.fz_N[1], w.contact[0], w.contact[1], w.tilt_rad, w.push_N[0],
                    w.push_N[1], w.push_N[2], w.est_com_m[0], w.est_com_m[1], w.est_com_m[2],
                    w.est_vcom_mps[0], w.est_vcom_mps[1], w.est_vcom_mps[2], w.tau_max_Nm, w.walk_phase,
                    w.walk_stance, w.t_decision_s, w.x_td_m, w.y_td_m, w.walk_steps, w.sagittal_index,
                    w.yaw_rad, w.q_leg_rad[0], w.q_leg_rad[1], w.q_leg_rad[2], w.q_leg_rad[3], w.q_leg_rad[4],
                    w.q_leg_rad[5], w.q_leg_rad[6], w.q_leg_rad[7], w.roll_rad, w.pitch_rad, w.tau_x_Nm,
                    w.tau_y_Nm, w.ll_flags, w.deferred_liftoffs, w.vfoot_l_mps[0], w.vfoot_l_mps[1],
                    w.vfoot_r_mps[0], w.vfoot_r_mps[1], w.omega_T_radps[0], w.omega_T_radps[1],
                    w.omega_T_radps[2], w.plan_fy_N[0], w.plan_fy_N[1], w.plan_fz_N[0], w.plan_fz_N[1],
                    w.ll_contact, w.f_des_N[0], w.f_des_N[1], w.n_des_Nm[0], w.n_des_Nm[1]);
      t << buf;  // the rigid feet's columns end the line
      std::snprintf(
          buf, sizeof buf,
          ",%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,"
          "%.2f,%.2f,%d,%d,%.2f,%.2f,%.2f,%.2f\n",
          w.ankle_q_rad[0], w.ankle_q_rad[1], w.ankle_q_rad[2], w.ankle_q_rad[3], w.ankle_u_radps[0],
          w.ankle_u_radps[1], w.ankle_u_radps[2], w.ankle_u_radps[3], w.ankle_tau_cmd_Nm[0],
          w.ankle_tau_cmd_Nm[1], w.ankle_tau_cmd_Nm[2], w.ankle_tau_cmd_Nm[3], w.ankle_tau_applied_Nm[0],
          w.ankle_tau_applied_Nm[1], w.ankle_tau_applied_Nm[2], w.ankle_tau_applied_Nm[3], w.foot_tau_W_Nm[0],
          w.foot_tau_W_Nm[1], w.foot_tau_W_Nm[2], w.foot_tau_W_Nm[3], w.corners[0], w.corners[1],
          w.plan_tau_Nm[0], w.plan_tau_Nm[1], w.plan_tau_Nm[2], w.plan_tau_Nm[3]);
      t << buf;
    }
    if (!t) {
      *error = dir + "/trace.csv: write failed";
      return false;
    }
  }
  return true;
}

}  // namespace stride::experiments
