#include "stride/core/dcm/dcm_planner.h"

#include <algorithm>
#include <cmath>

namespace stride::core::dcm {
namespace {

using policy::CoordinatorOutputs;
using policy::Phase;
using policy::Side;

bool finite_all(const double* v, int n) noexcept {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

double clamp(double v, double lo, double hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }

// The foot box (half sizes lf, wf) centred at c: q, the point of it nearest r;
// returns the squared distance from r to q.
double nearest_in_foot(const double* c, double lf, double wf, const double* r, double* q) noexcept {
  q[0] = c[0] + clamp(r[0] - c[0], -lf, lf);
  q[1] = c[1] + clamp(r[1] - c[1], -wf, wf);
  return (q[0] - r[0]) * (q[0] - r[0]) + (q[1] - r[1]) * (q[1] - r[1]);
}

// The CoP r held to the support: the foot box at the origin (other == nullptr: one
// foot), or the box swept from the origin to the other foot (the convex hull of
// both). Outside, r goes to the support's nearest point: for two feet the minimum
// over lambda in [0, 1] of the distance from r to the box at lambda o, convex in
// lambda, found by a golden-section search (fixed 40 steps). Returns whether r moved.
bool clamp_cop(const double* other, double lf, double wf, double* r) noexcept {
  const double origin[2] = {0.0, 0.0};
  double q[2];
  if (other == nullptr) {
    if (nearest_in_foot(origin, lf, wf, r, q) == 0.0) return false;
    r[0] = q[0];
    r[1] = q[1];
    return true;
  }
  auto nearest = [&](double lambda, double* p) {
    const double c[2] = {lambda * other[0], lambda * other[1]};
    return nearest_in_foot(c, lf, wf, r, p);
  };
  if (nearest(0.0, q) == 0.0 || nearest(1.0, q) == 0.0) return false;
  constexpr double kGolden = 0.6180339887498949;
  double a = 0.0, b = 1.0;
  double x1 = b - kGolden * (b - a), x2 = a + kGolden * (b - a);
  double f1 = nearest(x1, q), f2 = nearest(x2, q);
  for (int i = 0; i < 40; ++i) {
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kGolden * (b - a);
      f1 = nearest(x1, q);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kGolden * (b - a);
      f2 = nearest(x2, q);
    }
  }
  double best[2];
  double f_best = nearest(0.5 * (a + b), best);
  for (double lambda : {0.0, 1.0}) {
    const double f = nearest(lambda, q);
    if (f < f_best) {
      f_best = f;
      best[0] = q[0];
      best[1] = q[1];
    }
  }
  if (f_best <= 1e-18) return false;  // within 1 nm: inside (the search's round-off is left alone)
  r[0] = best[0];
  r[1] = best[1];
  return true;
}

// The acceleration to hold over the next hold_s of the cubic from (p, v) to
// (target, v_end) in T: its mean over that interval.
double cubic_hold_accel(double p, double v, double target, double T, double hold_s,
                        double v_end = 0.0) noexcept {
  const double c2 = (3.0 * (target - p) - (2.0 * v + v_end) * T) / (T * T);
  const double c3 = (v_end - v - 2.0 * c2 * T) / (3.0 * T * T);
  return 2.0 * c2 + 3.0 * c3 * std::min(hold_s, T);
}

// Double support: the LIPM's CoM acceleration toward the CoP and its torso
// moments (m h c''), no swing, the lift-off t_decision_s away.
void double_support_command(const double* c_m, const double* cop, double s, double w, double mh,
                            double t_decision_s, bool transition_due, CoordinatorOutputs& out) noexcept {
  const double w2 = w * w;
  out.cddot_des_mps2[0] = w2 * (c_m[0] - cop[0]);
  out.cddot_des_mps2[1] = w2 * (c_m[1] - s * cop[1]);
  out.tau_y_Nm = mh * out.cddot_des_mps2[0];
  out.tau_x_Nm = mh * out.cddot_des_mps2[1];
  out.pddot_swing_des_mps2[0] = out.pddot_swing_des_mps2[1] = out.pddot_swing_des_mps2[2] = 0.0;
  out.phase = Phase::kDoubleSupport;
  out.t_decision_s = t_decision_s;
  out.x_td_m = 0.0;
  out.y_td_m = 0.0;
  out.transition_due = transition_due;
}

void safe_command(CoordinatorOutputs& out) noexcept {
  out.cddot_des_mps2[0] = out.cddot_des_mps2[1] = 0.0;
  out.pddot_swing_des_mps2[0] = out.pddot_swing_des_mps2[1] = out.pddot_swing_des_mps2[2] = 0.0;
  out.tau_x_Nm = out.tau_y_Nm = 0.0;
  out.transition_due = false;
  out.terminal_swing = false;
}

}  // namespace

Status DcmPlanner::configure(const DcmConfig& c) noexcept {
  ready_ = false;
  seen_ = have_swing_ = have_other_ = have_cop_ = false;
  diag_ = DcmDiagnostics{};
  v_nom_mps_ = v_corr_mps_ = 0.0;
  landing_height_m_ = 0.0;
  const double all[] = {c.gravity_mps2,
                        c.lipm_height_m,
                        c.mass_kg,
                        c.step_time_nominal_s,
                        c.step_time_min_s,
                        c.step_time_max_s,
                        c.double_support_s,
                        c.double_support_min_s,
                        c.double_support_max_s,
                        c.double_support_dcm_tolerance_m,
                        c.step_width_nominal_m,
                        c.nominal_speed_gain,
                        c.nominal_speed_rate_mps2,
                        c.speed_integral_gain_1ps,
                        c.speed_correction_max_mps,
                        c.step_length_min_m,
                        c.step_length_max_m,
                        c.step_width_min_m,
                        c.step_width_max_m,
                        c.weight_step_x,
                        c.weight_step_y,
                        c.weight_tau,
                        c.weight_offset_x,
                        c.weight_offset_y,
                        c.dcm_gain_1ps,
                        c.cop_half_length_m,
                        c.cop_half_width_m,
                        c.cop_rate_max_mps,
                        c.swing_height_m,
                        c.swing_apex_fraction,
                        c.swing_min_horizon_s,
                        c.swing_max_accel_mps2,
                        c.swing_terminal_s,
                        c.swing_landing_height_max_m,
                        c.swing_landing_speed_mps,
                        c.transition_threshold_s,
                        c.control_period_s};
  if (!finite_all(all, static_cast<int>(sizeof(all) / sizeof(all[0])))) return Status::kInvalidArgument;
  const bool valid =
      c.gravity_mps2 > 0.0 && c.lipm_height_m > 0.0 && c.mass_kg > 0.0 && c.step_time_min_s > 0.0 &&
      c.step_time_min_s <= c.step_time_nominal_s && c.step_time_nominal_s <= c.step_time_max_s &&
      c.double_support_min_s >= 0.0 && c.double_support_min_s <= c.double_support_s &&
      c.double_support_s <= c.double_support_max_s && c.double_support_dcm_tolerance_m >= 0.0 &&
      c.nominal_speed_gain > 0.0 && c.nominal_speed_rate_mps2 >= 0.0 && c.speed_integral_gain_1ps >= 0.0 &&
      c.speed_correction_max_mps >= 0.0 && c.step_length_min_m <= c.step_length_max_m &&
      c.step_width_min_m <= c.step_width_max_m && c.weight_step_x > 0.0 && c.weight_step_y > 0.0 &&
      c.weight_tau > 0.0 && c.weight_offset_x > 0.0 && c.weight_offset_y > 0.0 && c.dcm_gain_1ps >= 0.0 &&
      c.cop_half_length_m >= 0.0 && c.cop_half_width_m >= 0.0 && c.cop_rate_max_mps >= 0.0 &&
      c.swing_height_m > 0.0 && c.swing_apex_fraction > 0.0 && c.swing_apex_fraction < 1.0 &&
      c.swing_min_horizon_s > 0.0 && c.swing_max_accel_mps2 > 0.0 && c.swing_terminal_s >= 0.0 &&
      c.swing_landing_height_max_m >= 0.0 && c.swing_landing_speed_mps >= 0.0 &&
      c.transition_threshold_s >= 0.0 && c.control_period_s > 0.0 && c.qp_max_iterations >= 1;
  if (!valid) return Status::kInvalidArgument;
  cfg_ = c;
  omega_ = std::sqrt(c.gravity_mps2 / c.lipm_height_m);
  ready_ = true;
  return Status::kOk;
}

void DcmPlanner::nominal(double v_des_mps, double* u_nom_m, double* b_nom_m) const noexcept {
  const double t_period = cfg_.step_time_nominal_s + cfg_.double_support_s;
  const double e = std::exp(omega_ * t_period);
  const double length = cfg_.nominal_speed_gain * v_des_mps * t_period;
  u_nom_m[0] = length;
  u_nom_m[1] = cfg_.step_width_nominal_m;
  b_nom_m[0] = length / (e - 1.0);
  b_nom_m[1] = -cfg_.step_width_nominal_m / (e + 1.0);
}

bool DcmPlanner::limit_cop_rate(double* r) noexcept {
  bool moved = false;
  if (have_cop_ && cfg_.cop_rate_max_mps > 0.0) {
    // Along the segment from the last CoP (so a convex support that holds both ends
    // holds the result), its larger axis at most the bound.
    const double d = cfg_.cop_rate_max_mps * cfg_.control_period_s;
    const double dx = r[0] - cop_m_[0], dy = r[1] - cop_m_[1];
    const double big = std::max(std::fabs(dx), std::fabs(dy));
    if (big > d) {
      const double f = d / big;
      r[0] = cop_m_[0] + f * dx;
      r[1] = cop_m_[1] + f * dy;
      moved = true;
    }
  }
  cop_m_[0] = r[0];
  cop_m_[1] = r[1];
  have_cop_ = true;
  return moved;
}

void DcmPlanner::note_phase(Phase phase, Side stance) noexcept {
  have_cop_ = false;  // a new phase, a new origin (and in double support a new support)
  if (phase == Phase::kDoubleSupport) {
    if (seen_ && last_phase_ == Phase::kSingleSupport && have_swing_) {
      // Touchdown (the swing foot is the new origin) or an aborted swing (same stance).
      const double sign = stance != last_stance_ ? -1.0 : 1.0;
      other_foot_m_[0] = sign * last_swing_m_[0];
      other_foot_m_[1] = sign * last_swing_m_[1];
      have_other_ = true;
      // A touchdown: the swing foot met the ground about a control period after the
      // last swing cycle; that height over the stance foot is the next descent's end.
      if (stance != last_stance_) {
        const double lim = cfg_.swing_landing_height_max_m;
        landing_height_m_ = clamp(last_swing_m_[2] + last_swing_vz_mps_ * cfg_.control_period_s, -lim, lim);
      }
    } else if (!(seen_ && last_phase_ == Phase::kDoubleSupport && last_stance_ == stance)) {
      have_other_ = false;
    }
  } else {
    have_swing_ = false;
  }
  last_phase_ = phase;
  last_stance_ = stance;
  seen_ = true;
}

void DcmPlanner::on_phase_change(Phase new_phase, Side new_stance) noexcept {
  if (!seen_ || new_phase != last_phase_ || new_stance != last_stance_) note_phase(new_phase, new_stance);
}

Status DcmPlanner::plan(const gait::StepPlanInputs& in, CoordinatorOutputs& out) noexcept {
  const policy::CoordinatorInputs& st = in.state;
  out.phase = st.phase;
  out.num_samples = 0;
  out.out_of_range = 0;
  out.values = policy::SubsystemValues{};
  out.terminal_swing = false;
  if (!ready_) {
    safe_command(out);
    out.status = Status::kNotReady;
    return out.status;
  }
  const bool single = st.phase == Phase::kSingleSupport;
  const bool finite_in = finite_all(st.c_m, 2) && finite_all(st.cdot_mps, 2) && std::isfinite(in.v_des_mps) &&
                         std::isfinite(in.time_in_phase_s) &&
                         (!single || (finite_all(st.p_swing_m, 3) && finite_all(st.pdot_swing_mps, 3)));
  Status status = Status::kNonFinite;
  if (finite_in) {
    if (!seen_ || st.phase != last_phase_ || st.stance != last_stance_) note_phase(st.phase, st.stance);
    const double s = st.stance == Side::kLeft ? -1.0 : 1.0;
    if (in.stop_requested) {
      v_nom_mps_ = 0.0;  // stopping: the capture step at once, not a gradual slow-down
    } else if (cfg_.nominal_speed_rate_mps2 > 0.0) {
      const double dv = cfg_.nominal_speed_rate_mps2 * cfg_.control_period_s;
      v_nom_mps_ += clamp(in.v_des_mps - v_nom_mps_, -dv, dv);
    } else {
      v_nom_mps_ = in.v_des_mps;
    }
    if (cfg_.speed_integral_gain_1ps > 0.0) {
      const double lim = cfg_.speed_correction_max_mps;
      v_corr_mps_ = clamp(
          v_corr_mps_ + cfg_.speed_integral_gain_1ps * (v_nom_mps_ - st.cdot_mps[0]) * cfg_.control_period_s,
          -lim, lim);
    }
    const double v_plan = v_nom_mps_ + v_corr_mps_;
    diag_.v_nominal_mps = v_plan;
    diag_.v_correction_mps = v_corr_mps_;
    status = single ? plan_single(in, v_plan, s, out) : plan_double(in, v_plan, s, out);
  }
  const bool finite_out = std::isfinite(out.cddot_des_mps2[0]) && std::isfinite(out.cddot_des_mps2[1]) &&
                          finite_all(out.pddot_swing_des_mps2, 3) && std::isfinite(out.t_decision_s) &&
                          std::isfinite(out.x_td_m) && std::isfinite(out.y_td_m) &&
                          std::isfinite(out.tau_x_Nm) && std::isfinite(out.tau_y_Nm);
  if (!finite_in || !finite_out) {
    safe_command(out);
    status = Status::kNonFinite;
  }
  out.status = status;
  return status;
}

Status DcmPlanner::plan_single(const gait::StepPlanInputs& in, double v_nom, double s,
                               CoordinatorOutputs& out) noexcept {
  const policy::CoordinatorInputs& st = in.state;
  const double w = omega_;
  const double xi[2] = {st.c_m[0] + st.cdot_mps[0] / w, s * (st.c_m[1] + st.cdot_mps[1] / w)};
  const double t_e = std::max(0.0, in.time_in_phase_s);
  double u_nom[2], b_nom[2];
  nominal(v_nom, u_nom, b_nom);
  const double tau_nom = std::exp(w * cfg_.step_time_nominal_s);

  // Step time bounds: not in the past; past T_max the step is due now.
  const double t_lo = std::max(cfg_.step_time_min_s, t_e);
  const double t_hi = std::max(cfg_.step_time_max_s, t_lo);
  // The DCM at the step's end, with the CoP at the stance foot: xi(T) = alpha tau.
  const double decay = std::exp(-w * t_e);
  const double alpha[2] = {xi[0] * decay, xi[1] * decay};

  QpProblem<5, 2, 3> p;
  const double wts[5] = {cfg_.weight_step_x, cfg_.weight_step_y, cfg_.weight_tau, cfg_.weight_offset_x,
                         cfg_.weight_offset_y};
  const double z_nom[5] = {u_nom[0], u_nom[1], tau_nom, b_nom[0], b_nom[1]};
  p.H.setZero();
  for (int i = 0; i < 5; ++i) {
    p.H(i, i) = wts[i];
    p.g(i) = -wts[i] * z_nom[i];
  }
  p.A << 1.0, 0.0, -alpha[0], 1.0, 0.0,  //
      0.0, 1.0, -alpha[1], 0.0, 1.0;
  p.b.setZero();
  p.C.setZero();
  p.C(0, 0) = p.C(1, 1) = p.C(2, 2) = 1.0;
  p.lb << cfg_.step_length_min_m, cfg_.step_width_min_m, std::exp(w * t_lo);
  p.ub << cfg_.step_length_max_m, cfg_.step_width_max_m, std::exp(w * t_hi);
  QpSettings qs;
  qs.max_iterations = cfg_.qp_max_iterations;
  QpResult<5, 2, 3> r;
  const QpStatus qst = solve_qp(p, r, qs);

  double u[2], b[2], t_step;
  Status status = Status::kOk;
  if (qst == QpStatus::kOk) {
    u[0] = r.x(0);
    u[1] = r.x(1);
    b[0] = r.x(3);
    b[1] = r.x(4);
    t_step = std::log(std::max(r.x(2), 1e-12)) / w;
  } else {
    // Not expected (b is free, so the QP is always feasible): the nominal time
    // within its bounds and the step that keeps b nominal, within the box.
    t_step = clamp(cfg_.step_time_nominal_s, t_lo, t_hi);
    const double tau = std::exp(w * t_step);
    u[0] = clamp(alpha[0] * tau - b_nom[0], cfg_.step_length_min_m, cfg_.step_length_max_m);
    u[1] = clamp(alpha[1] * tau - b_nom[1], cfg_.step_width_min_m, cfg_.step_width_max_m);
    b[0] = alpha[0] * tau - u[0];
    b[1] = alpha[1] * tau - u[1];
    status = Status::kInfeasible;
  }
  t_step = clamp(t_step, t_lo, t_hi);
  const double t_rem = t_step - t_e;

  // CoP: at the stance foot, plus the DCM tracking term toward the reference that
  // ends at u* + b_nom (Englsberger), clamped to the foot.
  const double to_end = std::exp(-w * t_rem);
  const double gain = 1.0 + cfg_.dcm_gain_1ps / w;
  double cop[2] = {gain * (xi[0] - (u[0] + b_nom[0]) * to_end), gain * (xi[1] - (u[1] + b_nom[1]) * to_end)};
  bool cop_clamped = clamp_cop(nullptr, cfg_.cop_half_length_m, cfg_.cop_half_width_m, cop);
  cop_clamped = limit_cop_rate(cop) || cop_clamped;
  const double w2 = w * w;
  out.cddot_des_mps2[0] = w2 * (st.c_m[0] - cop[0]);
  out.cddot_des_mps2[1] = w2 * (st.c_m[1] - s * cop[1]);
  const double mg = cfg_.mass_kg * cfg_.gravity_mps2;
  out.tau_y_Nm = -mg * cop[0];
  out.tau_x_Nm = -mg * s * cop[1];

  // Swing foot: minimum-effort cubics re-planned each cycle, landing with zero velocity.
  const double target[2] = {u[0], s * u[1]};
  const double horizon = std::max(t_rem, cfg_.swing_min_horizon_s);
  const double a_max = cfg_.swing_max_accel_mps2;
  const double hold = cfg_.control_period_s;
  for (int k = 0; k < 2; ++k) {
    out.pddot_swing_des_mps2[k] = clamp(
        cubic_hold_accel(st.p_swing_m[k], st.pdot_swing_mps[k], target[k], horizon, hold), -a_max, a_max);
  }
  const double t_apex = cfg_.swing_apex_fraction * t_step;
  const bool rising = t_e < t_apex;
  const double z_target = rising ? cfg_.swing_height_m : landing_height_m_;
  const double z_horizon = rising ? std::max(t_apex - t_e, cfg_.swing_min_horizon_s) : horizon;
  const double vz_end = rising ? 0.0 : -cfg_.swing_landing_speed_mps;
  out.pddot_swing_des_mps2[2] =
      clamp(cubic_hold_accel(st.p_swing_m[2], st.pdot_swing_mps[2], z_target, z_horizon, hold, vz_end),
            -a_max, a_max);

  out.phase = Phase::kSingleSupport;
  out.t_decision_s = t_rem;
  out.x_td_m = target[0];
  out.y_td_m = target[1];
  out.transition_due = t_rem <= cfg_.transition_threshold_s;
  out.terminal_swing = t_rem < cfg_.swing_terminal_s;

  last_swing_m_[0] = st.p_swing_m[0];
  last_swing_m_[1] = st.p_swing_m[1];
  last_swing_m_[2] = st.p_swing_m[2];
  last_swing_vz_mps_ = st.pdot_swing_mps[2];
  have_swing_ = true;

  DcmDiagnostics& d = diag_;
  d.qp_status = qst;
  d.qp_iterations = r.iterations;
  d.step_time_s = t_step;
  for (int k = 0; k < 2; ++k) {
    d.u_m[k] = u[k];
    d.b_m[k] = b[k];
    d.b_nominal_m[k] = b_nom[k];
    d.u_nominal_m[k] = u_nom[k];
    d.xi_m[k] = xi[k];
    d.cop_m[k] = cop[k];
  }
  d.cop_clamped = cop_clamped;
  const double eps = 1e-9;
  d.step_x_at_bound = u[0] <= cfg_.step_length_min_m + eps || u[0] >= cfg_.step_length_max_m - eps;
  d.step_y_at_bound = u[1] <= cfg_.step_width_min_m + eps || u[1] >= cfg_.step_width_max_m - eps;
  d.time_at_bound = t_step <= t_lo + eps || t_step >= t_hi - eps;
  d.stop_hold = false;
  d.landing_height_m = landing_height_m_;
  return status;
}

Status DcmPlanner::plan_double(const gait::StepPlanInputs& in, double v_nom, double s,
                               CoordinatorOutputs& out) noexcept {
  const policy::CoordinatorInputs& st = in.state;
  const double w = omega_;
  const double xi[2] = {st.c_m[0] + st.cdot_mps[0] / w, s * (st.c_m[1] + st.cdot_mps[1] / w)};
  const double t_e = std::max(0.0, in.time_in_phase_s);
  double u_nom[2], b_nom[2];
  nominal(v_nom, u_nom, b_nom);

  // The lift-off target: the nominal DCM at the start of single support.
  const double to_lo = std::exp(-w * cfg_.step_time_nominal_s);
  const double xi_lo[2] = {(u_nom[0] + b_nom[0]) * to_lo, (u_nom[1] + b_nom[1]) * to_lo};
  // CoP: at the next stance foot plus the DCM tracking term toward the reference
  // that reaches xi_lo at lift-off, clamped to the support of both feet.
  const double other[2] = {have_other_ ? other_foot_m_[0] : 0.0,
                           have_other_ ? s * other_foot_m_[1] : cfg_.step_width_nominal_m};
  const double gain = 1.0 + cfg_.dcm_gain_1ps / w;
  double cop[2];
  bool cop_clamped = false;
  auto track = [&](double t_rem_s) {
    const double to_end = std::exp(-w * t_rem_s);
    for (int k = 0; k < 2; ++k) cop[k] = gain * (xi[k] - xi_lo[k] * to_end);
    cop_clamped = clamp_cop(other, cfg_.cop_half_length_m, cfg_.cop_half_width_m, cop);
    return std::hypot(xi[0] - xi_lo[0] * to_end, xi[1] - xi_lo[1] * to_end);
  };
  // Stopping with the feet side by side (within half a foot length) and the DCM
  // inside their support: no lift-off; the DCM is brought to rest at the feet's
  // midpoint (r = centre + (1 + k/omega)(xi - centre), so xi' = -k (xi - centre)),
  // the CoP clamped to the support. Otherwise the double support goes on as when
  // walking, at its shortest: the next (capture) step brings the feet together.
  double xi_in[2] = {xi[0], xi[1]};
  const bool side_by_side = std::fabs(other[0]) <= cfg_.cop_half_length_m;
  if (in.stop_requested && side_by_side &&
      !clamp_cop(other, cfg_.cop_half_length_m, cfg_.cop_half_width_m, xi_in)) {
    const double centre[2] = {0.5 * other[0], 0.5 * other[1]};
    for (int k = 0; k < 2; ++k) cop[k] = centre[k] + gain * (xi[k] - centre[k]);
    cop_clamped = clamp_cop(other, cfg_.cop_half_length_m, cfg_.cop_half_width_m, cop);
    // No lift-off planned.
    double_support_command(st.c_m, cop, s, w, cfg_.mass_kg * cfg_.lipm_height_m, cfg_.double_support_s, false,
                           out);
    DcmDiagnostics& d = diag_;
    d = DcmDiagnostics{};
    d.qp_status = QpStatus::kOk;
    d.v_nominal_mps = v_nom;
    d.v_correction_mps = v_corr_mps_;
    d.stop_hold = true;
    for (int k = 0; k < 2; ++k) {
      d.b_nominal_m[k] = b_nom[k];
      d.u_nominal_m[k] = u_nom[k];
      d.xi_m[k] = xi[k];
      d.cop_m[k] = cop[k];
    }
    d.cop_clamped = cop_clamped;
    return Status::kOk;
  }

  // Length: nominal; extended to the maximum while the DCM is far from its
  // reference and the CoP can still bring it back; the shortest when it cannot
  // (the CoP saturated at the support's edge): then only a step recovers.
  const double err = track(std::max(0.0, cfg_.double_support_s - t_e));
  const bool saturated = cop_clamped;
  double t_end = cfg_.double_support_s;
  if (saturated || in.stop_requested) {
    t_end = cfg_.double_support_min_s;
  } else if (err > cfg_.double_support_dcm_tolerance_m) {
    t_end = cfg_.double_support_max_s;
  }
  t_end = std::max(t_end, cfg_.double_support_min_s);
  const double t_rem = std::max(0.0, t_end - t_e);
  (void)track(t_rem);
  cop_clamped = limit_cop_rate(cop) || cop_clamped;
  double_support_command(st.c_m, cop, s, w, cfg_.mass_kg * cfg_.lipm_height_m, t_rem,
                         t_rem <= cfg_.transition_threshold_s, out);

  DcmDiagnostics& d = diag_;
  d.qp_status = QpStatus::kOk;
  d.qp_iterations = 0;
  d.step_time_s = t_end;
  for (int k = 0; k < 2; ++k) {
    d.u_m[k] = 0.0;
    d.b_m[k] = 0.0;
    d.b_nominal_m[k] = b_nom[k];
    d.u_nominal_m[k] = u_nom[k];
    d.xi_m[k] = xi[k];
    d.cop_m[k] = cop[k];
  }
  d.cop_clamped = cop_clamped;
  d.step_x_at_bound = d.step_y_at_bound = d.time_at_bound = false;
  d.stop_hold = false;
  return Status::kOk;
}

}  // namespace stride::core::dcm
