#include "stride/core/gait/gait.h"

#include <cmath>

namespace stride::core::gait {

namespace {

namespace mdl = stride::core::model;

constexpr int other(Side s) noexcept { return s == Side::kLeft ? 1 : 0; }
constexpr int idx(Side s) noexcept { return s == Side::kLeft ? 0 : 1; }

void liftoff(double t_s, StepPlanner& planner, GaitState& st) noexcept {
  st.telemetry.phase = Phase::kSingleSupport;
  st.x_td_latched = false;
  for (auto& a : st.swing_cmd_mps2) a[0] = a[1] = a[2] = 0.0;
  st.swing_cmd_head = 0;
  st.phase_start_s = t_s;
  st.max_swing_height_m = 0.0;
  planner.on_phase_change(Phase::kSingleSupport, st.telemetry.stance);
}

void touchdown(double t_s, StepPlanner& planner, GaitState& st) noexcept {
  GaitTelemetry& tel = st.telemetry;
  tel.stance = tel.stance == Side::kLeft ? Side::kRight : Side::kLeft;
  tel.phase = Phase::kDoubleSupport;
  st.phase_start_s = t_s;
  ++tel.steps;
  planner.on_phase_change(Phase::kDoubleSupport, tel.stance);
}

// The commanded speed: the operator's v_des (0 once stopping), ramped if configured.
void ramp(const GaitConfig& cfg, const GaitInputs& in, GaitState& st) noexcept {
  GaitTelemetry& tel = st.telemetry;
  const double v_target = st.stop_requested ? 0.0 : in.v_des_mps;
  if (cfg.v_des_ramp_mps2 > 0.0) {
    const double dv_max = cfg.v_des_ramp_mps2 * in.dt_s;
    const double dv = v_target - tel.v_cmd_mps;
    tel.v_cmd_mps += dv > dv_max ? dv_max : (dv < -dv_max ? -dv_max : dv);
  } else {
    tel.v_cmd_mps = v_target;
  }
}

// The lag prediction's cycles (GaitConfig::swing_lag_s).
int swing_lag_cycles(const GaitConfig& cfg, double dt_s) noexcept {
  if (!(cfg.swing_lag_s > 0.0) || !(dt_s > 0.0)) return 0;
  const double n = std::round(cfg.swing_lag_s / dt_s);
  return n < 1.0 ? 1 : (n > kMaxSwingLagCycles ? kMaxSwingLagCycles : static_cast<int>(n));
}

// The swing foot's state n cycles ahead under a pure delay of n cycles: the
// accelerations commanded in the last n cycles (held over their cycle) are still
// to act: dv = sum a_k dt, dp = v n dt + sum a_k dt^2 (k - 1/2), k = 1 the newest.
void predict_swing(const GaitState& st, int n, double dt_s, mdl::Vec3& p, mdl::Vec3& v) noexcept {
  mdl::Vec3 dv = mdl::Vec3::Zero(), dp = v * (n * dt_s);
  for (int k = 1; k <= n; ++k) {
    const double* a = st.swing_cmd_mps2[(st.swing_cmd_head - k + kMaxSwingLagCycles) % kMaxSwingLagCycles];
    const mdl::Vec3 ak(a[0], a[1], a[2]);
    dv += ak * dt_s;
    dp += ak * (dt_s * dt_s * (k - 0.5));
  }
  p += dp;
  v += dv;
}

}  // namespace

void gait_reset(const estimation::Estimate& e, double t_s, GaitState& state) noexcept {
  state = GaitState{};
  state.phase_start_s = t_s;
  state.heading_rad = e.heading_rad;
  const double s = std::sin(state.heading_rad), c = std::cos(state.heading_rad);
  auto lateral = [&](const mdl::Vec3& p) {
    return -s * (p.x() - e.com_W_m.x()) + c * (p.y() - e.com_W_m.y());
  };
  state.telemetry.stance =
      std::fabs(lateral(e.p_W_foot_m[1])) < std::fabs(lateral(e.p_W_foot_m[0])) ? Side::kRight : Side::kLeft;
  state.telemetry.phase = Phase::kDoubleSupport;
}

Status gait_step(const GaitConfig& cfg, const estimation::Estimate& e, const GaitInputs& gin,
                 StepPlanner& planner, GaitState& st, GaitWorkspace& ws,
                 lowlevel::LowLevelCommand& cmd) noexcept {
  GaitTelemetry& tel = st.telemetry;
  const double t_s = gin.t_s;
  ramp(cfg, gin, st);
  tel.sagittal_index = planner.sagittal_index_for(tel.v_cmd_mps);

  const double cs = std::cos(st.heading_rad), sn = std::sin(st.heading_rad);
  auto to_h = [&](const mdl::Vec3& w, double* out2) {
    out2[0] = cs * w.x() + sn * w.y();
    out2[1] = -sn * w.x() + cs * w.y();
  };
  policy::CoordinatorOutputs& out = tel.out;
  bool single = false;
  bool lifted_now = false;  // this cycle's pass 0 lifted off (pass 1 checks the swing it starts)
  const double phase_start_before_s = st.phase_start_s;
  int sw = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const int sti = idx(tel.stance);
    sw = other(tel.stance);
    single = tel.phase == Phase::kSingleSupport;
    tel.time_in_phase_s = t_s - st.phase_start_s;
    const bool may_switch = pass == 0;

    if (single) {
      const double h = e.p_W_foot_m[sw].z();
      if (h > st.max_swing_height_m) st.max_swing_height_m = h;
      // Touchdown: the swing foot's sensor sees the ground after a real swing.
      if (may_switch && e.contact[sw] && tel.time_in_phase_s >= cfg.min_swing_s &&
          st.max_swing_height_m >= cfg.min_clearance_m) {
        touchdown(t_s, planner, st);
        continue;
      }
      // An aborted swing: the lifted foot never cleared the ground, still carries
      // load, and the last plan puts its touchdown sooner than the shortest swing:
      // it would be dragged as a swing foot. Back to double support, same stance.
      if (may_switch && cfg.abort_unclear_swing && e.contact[sw] &&
          st.max_swing_height_m < cfg.min_clearance_m && out.t_decision_s < cfg.min_planned_swing_s) {
        tel.phase = Phase::kDoubleSupport;
        st.phase_start_s = t_s;
        ++tel.aborted_swings;
        planner.on_phase_change(Phase::kDoubleSupport, tel.stance);
        continue;
      }
      if (tel.time_in_phase_s > cfg.max_swing_s) return Status::kInfeasible;
    } else if (!st.stop_requested && tel.time_in_phase_s > cfg.max_double_support_s) {
      return Status::kInfeasible;
    }

    // The planner's inputs: heading frame, origin at the stance foot.
    StepPlanInputs pin;
    policy::CoordinatorInputs& in = pin.state;
    in.phase = tel.phase;
    in.stance = tel.stance;
    in.sagittal_index = tel.sagittal_index;
    to_h(e.com_W_m - e.p_W_foot_m[sti], in.c_m);
    to_h(e.comdot_W_mps, in.cdot_mps);
    if (single) {
      mdl::Vec3 p_sw = e.p_W_foot_m[sw], v_sw = e.v_W_foot_mps[sw];
      if (const int n = swing_lag_cycles(cfg, gin.dt_s); n > 0) predict_swing(st, n, gin.dt_s, p_sw, v_sw);
      to_h(p_sw - e.p_W_foot_m[sti], in.p_swing_m);
      to_h(v_sw, in.pdot_swing_mps);
      in.p_swing_m[2] = p_sw.z() - e.p_W_foot_m[sti].z();
      in.pdot_swing_mps[2] = v_sw.z();
      in.max_step_ahead_of_com_m = cfg.max_step_ahead_of_com_m;
      in.max_swing_speed_mps = cfg.max_swing_speed_mps;
      if (cfg.latch_touchdown_x_s > 0.0) {
        in.latch_x_td_below_s = cfg.latch_touchdown_x_s;
        in.latched_x_td_valid = st.x_td_latched;
        in.latched_x_td_m = st.x_td_latched_m;
        in.latched_t_td_s = st.t_td_latched_s;
        in.now_s = t_s;
      }
    } else {
      in.time_in_phase_s = tel.time_in_phase_s;
    }
    pin.v_des_mps = tel.v_cmd_mps;
    pin.time_in_phase_s = tel.time_in_phase_s;
    pin.stop_requested = st.stop_requested;
    const Status ps = planner.plan(pin, out);
    if (ps != Status::kOk && ps != Status::kOutOfRange) return ps;

    // Deferred lift-off: the swing the single-support plan would end at once
    // (touchdown sooner than the shortest swing) is not started: it would drag the
    // loaded foot. Stay in double support with pass 0's plan; the check repeats
    // every cycle.
    if (lifted_now && out.t_decision_s < cfg.min_planned_swing_s) {
      tel.phase = Phase::kDoubleSupport;
      st.phase_start_s = phase_start_before_s;
      tel.time_in_phase_s = t_s - st.phase_start_s;
      out = ws.double_support_out;
      single = false;
      ++tel.deferred_liftoffs;
      planner.on_phase_change(Phase::kDoubleSupport, tel.stance);
      break;
    }

    // The planner's held touchdown place, kept for the next cycles of this swing.
    if (single && out.x_td_latched) {
      st.x_td_latched = true;
      st.x_td_latched_m = out.x_td_m;
      st.t_td_latched_s = out.latched_t_td_s;
    }

    // Stopped: in double support, slow, and asked to stop. Stay in double support.
    const double speed = std::hypot(e.comdot_W_mps.x(), e.comdot_W_mps.y());
    if (st.stop_requested && !single && speed < cfg.stop_speed_mps) st.stopped = true;

    // Lift-off when the planner's lift-off is due (not once stopped), or when the
    // trailing leg nears full extension.
    const bool out_of_reach =
        cfg.liftoff_knee_rad > 0.0 && e.q[mdl::q_knee(static_cast<Side>(sw))] < cfg.liftoff_knee_rad;
    if (may_switch && !single && !st.stopped && (out.transition_due || out_of_reach) &&
        tel.time_in_phase_s >= cfg.min_double_support_s) {
      if (!out.transition_due) ++tel.reach_liftoffs;
      if (cfg.min_planned_swing_s > 0.0) {
        ws.double_support_out = out;
        lifted_now = true;
      }
      liftoff(t_s, planner, st);
      continue;
    }
    break;
  }

  cmd = lowlevel::LowLevelCommand{};
  cmd.cddot_x_des_mps2 = cs * out.cddot_des_mps2[0] - sn * out.cddot_des_mps2[1];
  cmd.cddot_y_des_mps2 = sn * out.cddot_des_mps2[0] + cs * out.cddot_des_mps2[1];
  cmd.torso_yaw_des_rad = st.heading_rad;
  cmd.attitude_priority_scale = cfg.attitude_priority ? 1.0 : 0.0;
  if (single) {
    // Touchdown overdue (the planner's is due, or the held touchdown time has passed) and
    // no contact: the ground is lower than planned. The plan holds the foot at the stance
    // foot's height, so once it is there its z is the gait's descent, not the plan's.
    double az = out.pddot_swing_des_mps2[2];
    const bool overdue = out.transition_due || (st.x_td_latched && t_s >= st.t_td_latched_s);
    if (overdue && !e.contact[sw]) {
      const bool at_plan_height = e.p_W_foot_m[sw].z() <= e.p_W_foot_m[idx(tel.stance)].z();
      az = (at_plan_height ? 0.0 : az) - cfg.seek_ground_mps2;
    }
    cmd.pddot_swing_des_W_mps2 =
        mdl::Vec3(cs * out.pddot_swing_des_mps2[0] - sn * out.pddot_swing_des_mps2[1],
                  sn * out.pddot_swing_des_mps2[0] + cs * out.pddot_swing_des_mps2[1], az);
    cmd.lift[static_cast<std::size_t>(sw)] = true;
    double* a = st.swing_cmd_mps2[st.swing_cmd_head];
    for (int i = 0; i < 3; ++i) a[i] = cmd.pddot_swing_des_W_mps2[i];
    st.swing_cmd_head = (st.swing_cmd_head + 1) % kMaxSwingLagCycles;
  }
  return Status::kOk;
}

}  // namespace stride::core::gait
