#include "stride/core/policy/coordinator.h"

#include <algorithm>
#include <cmath>

#include "search_common.h"

namespace stride::core::policy {

using detail::pack_oor;
using detail::sign_of;

namespace {

bool finite_all(const double* v, int n) noexcept {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

int clamp_samples(int k) noexcept { return k < 3 ? 3 : (k > kMaxTdSamples ? kMaxTdSamples : k); }

// n samples evenly spaced over [lo, hi].
void even_samples(float lo, float hi, int n, float* out) noexcept {
  for (int k = 0; k < n; ++k) out[k] = lo + (hi - lo) * static_cast<float>(k) / static_cast<float>(n - 1);
}

// Sorts v[0 .. n) ascending (insertion sort: build time, n small).
void sort_ascending(float* v, int n) noexcept {
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && v[j - 1] > v[j]; --j) {
      const float tmp = v[j];
      v[j] = v[j - 1];
      v[j - 1] = tmp;
    }
}

}  // namespace

Status Coordinator::build(const PolicyTables& t, const CoordinatorConfig& cfg, Coordinator* out) noexcept {
  if (out == nullptr) return Status::kInvalidArgument;
  if (t.num_sagittal < 1 || t.num_sagittal > kMaxSagittalTables) return Status::kInvalidArgument;
  if (!(cfg.mass_kg > 0) || !(cfg.lipm_height_m > 0) || !(cfg.omega_sq_1ps2 > 0) ||
      !(cfg.terminal_swing.start_s >= 0) || !(cfg.terminal_swing.min_horizon_s > 0) ||
      cfg.refine.subdivisions < 0 || cfg.fits.polish_iterations < 0)
    return Status::kInvalidArgument;
  for (int a = 0; a < 3; ++a)
    if (!(cfg.terminal_swing.effort_weight[a] > 0) ||
        !std::isfinite(cfg.terminal_swing.touchdown_velocity_weight[a]))
      return Status::kInvalidArgument;
  Coordinator c;
  c.cfg_ = cfg;
  c.num_sagittal_ = t.num_sagittal;
  if (const Status st = c.make_tables(t); st != Status::kOk) return st;
  c.make_td_samples();
  c.make_dt_samples();
  if (cfg.search == CoordinatorConfig::Search::kTableScan)
    if (const Status st = c.make_scan_samples(); st != Status::kOk) return st;
  c.ready_ = true;
  *out = c;
  return Status::kOk;
}

// Every table validated (rank, fields, matching grids); the first error is kept.
Status Coordinator::make_tables(const PolicyTables& t) noexcept {
  Status st = Status::kOk;
  auto chk = [&st](Status s) {
    if (st == Status::kOk && s != Status::kOk) st = s;
  };
  for (int i = 0; i < t.num_sagittal; ++i) {
    chk(GridTable<4>::make(t.sagittal[i].single, 2, &sag_[i].single));
    chk(GridTable<3>::make(t.sagittal[i].dbl, 2, &sag_[i].dbl));
    chk(GridTable<3>::make(t.sagittal[i].fit, 3, &sag_[i].fit));
  }
  chk(GridTable<4>::make(t.coronal_single, 2, &cor_single_));
  chk(GridTable<3>::make(t.coronal_double, 2, &cor_double_));
  chk(GridTable<3>::make(t.coronal_fit, 3, &cor_fit_));
  chk(GridTable<3>::make(t.swing_x, 2, &swing_[0]));
  chk(GridTable<3>::make(t.swing_y, 2, &swing_[1]));
  chk(GridTable<3>::make(t.swing_z, 2, &swing_[2]));
  chk(GridTable<2>::make(t.swing_x_fit, 3, &swing_fit_[0]));
  chk(GridTable<2>::make(t.swing_y_fit, 3, &swing_fit_[1]));
  return st;
}

// Single support (kFits): t_td samples over the first sagittal fit's t_td axis,
// and their positions on every fit table's t axis.
void Coordinator::make_td_samples() noexcept {
  const GridTable<3>& f0 = sag_[0].fit;
  td_lo_ = f0.axis_min(2);
  td_hi_ = f0.axis_max(2);
  const int K =
      clamp_samples(cfg_.fits.num_td_samples > 0 ? cfg_.fits.num_td_samples : static_cast<int>(f0.n(2)));
  num_td_ = K;
  even_samples(td_lo_, td_hi_, K, td_samples_.data());
  for (int i = 0; i < num_sagittal_; ++i)
    for (int k = 0; k < K; ++k) sag_[i].fit_t[k] = sag_[i].fit.axis_pos(2, td_samples_[k]);
  for (int k = 0; k < K; ++k) {
    cor_fit_t_[k] = cor_fit_.axis_pos(2, td_samples_[k]);
    swing_fit_t_[0][k] = swing_fit_[0].axis_pos(1, td_samples_[k]);
    swing_fit_t_[1][k] = swing_fit_[1].axis_pos(1, td_samples_[k]);
    swing_z_t_[k] = swing_[2].axis_pos(2, td_samples_[k]);
  }
}

// Double support: t_t samples over the first sagittal double table's t_t axis.
void Coordinator::make_dt_samples() noexcept {
  const GridTable<3>& d0 = sag_[0].dbl;
  const int n = cfg_.double_support.num_samples;
  const int Kd = clamp_samples(n > 0 ? n : static_cast<int>(4 * (d0.n(2) - 1) + 1));
  num_dt_ = Kd;
  even_samples(d0.axis_min(2), d0.axis_max(2), Kd, dt_samples_.data());
  for (int i = 0; i < num_sagittal_; ++i)
    for (int k = 0; k < Kd; ++k) sag_[i].dbl_t[k] = sag_[i].dbl.axis_pos(2, dt_samples_[k]);
  for (int k = 0; k < Kd; ++k) cor_dbl_t_[k] = cor_double_.axis_pos(2, dt_samples_[k]);
}

// kTableScan: the t_td nodes of every single-support table (union), the
// terminal samples and the terminal start; sorted, duplicates removed.
Status Coordinator::make_scan_samples() noexcept {
  const auto too_big = [](std::uint32_t n, int max) { return n > static_cast<std::uint32_t>(max); };
  if (too_big(cor_single_.n(3), kMaxScanNodes) || too_big(swing_[0].n(0), kMaxScanNodes) ||
      too_big(swing_[1].n(0), kMaxScanNodes) || too_big(swing_[2].n(2), kMaxTdSamples))
    return Status::kInvalidArgument;
  for (int i = 0; i < num_sagittal_; ++i)
    if (too_big(sag_[i].single.n(3), kMaxScanNodes)) return Status::kInvalidArgument;
  float cand[4 * kMaxTdSamples];
  int nc = 0;
  auto push = [&](float tv) {
    if (!(tv >= td_lo_ - 1e-6f && tv <= td_hi_ + 1e-6f) || nc >= 4 * kMaxTdSamples) return;
    cand[nc++] = tv;
  };
  auto push_axis = [&](const auto& g, int axis) {
    for (std::uint32_t i = 0; i < g.n(axis); ++i) push(g.axis_value(axis, i));
  };
  for (int i = 0; i < num_sagittal_; ++i) push_axis(sag_[i].single, 2);
  push_axis(cor_single_, 2);
  for (int a = 0; a < 3; ++a) push_axis(swing_[a], 2);
  const float tsw = static_cast<float>(cfg_.terminal_swing.start_s);
  if (tsw > 0.0f) {
    push(tsw);
    const float h = static_cast<float>(cfg_.scan.terminal_step_s);
    if (h > 0.0f)
      for (int j = 1; static_cast<float>(j) * h < tsw - 1e-6f && j < kMaxTdSamples; ++j)
        push(static_cast<float>(j) * h);
  }
  sort_ascending(cand, nc);
  int ns = 0;
  for (int i = 0; i < nc; ++i) {
    if (ns > 0 && cand[i] - scan_samples_[ns - 1] < 1e-5f) continue;
    if (ns >= kMaxTdSamples) return Status::kInvalidArgument;
    scan_samples_[ns++] = cand[i];
  }
  if (ns < 1) return Status::kInvalidArgument;
  num_scan_ = ns;
  for (int k = 0; k < ns; ++k) {
    const float tk = scan_samples_[k];
    for (int i = 0; i < num_sagittal_; ++i) sag_[i].scan_t[k] = sag_[i].single.axis_pos(2, tk);
    scan_cor_t_[k] = cor_single_.axis_pos(2, tk);
    for (int a = 0; a < 3; ++a) scan_swing_t_[a][k] = swing_[a].axis_pos(2, tk);
  }
  return Status::kOk;
}

int Coordinator::sagittal_index_for(double v_des_mps) const noexcept {
  int best = 0;
  double bd = 1e300;
  for (int i = 0; i < num_sagittal_; ++i) {
    const double d = std::fabs(static_cast<double>(sag_[i].single.view().v_des_mps) - v_des_mps);
    if (d < bd) {
      bd = d;
      best = i;
    }
  }
  return best;
}

Coordinator::MirroredState Coordinator::mirror(const CoordinatorInputs& in) noexcept {
  const float s = sign_of(in.stance);
  MirroredState m{};
  m.cx = static_cast<float>(in.c_m[0]);
  m.vx = static_cast<float>(in.cdot_mps[0]);
  m.cy = s * static_cast<float>(in.c_m[1]);
  m.vy = s * static_cast<float>(in.cdot_mps[1]);
  m.px = static_cast<float>(in.p_swing_m[0]);
  m.vpx = static_cast<float>(in.pdot_swing_mps[0]);
  m.py = s * static_cast<float>(in.p_swing_m[1]);
  m.vpy = s * static_cast<float>(in.pdot_swing_mps[1]);
  m.pz = static_cast<float>(in.p_swing_m[2]);
  m.vpz = static_cast<float>(in.pdot_swing_mps[2]);
  return m;
}

SubsystemValues Coordinator::full_values(int si, const MirroredState& m, float t, float x, float y,
                                         std::uint8_t* oor) const noexcept {
  const TerminalSwingConfig& tc = cfg_.terminal_swing;
  SubsystemValues v;
  bool o[5] = {false, false, false, false, false};
  const TerminalTails tl = terminal_tails(tc, swing_, {m.vpx, m.vpy, m.vpz}, m.pz, &o[2]);
  const float xs[4] = {m.cx, m.vx, t, x};
  v.sagittal = sag_[si].single.lookup(0, xs, &o[0]);
  const float xr[4] = {m.cy, m.vy, t, y};
  v.coronal = cor_single_.lookup(0, xr, &o[1]);
  v.swing_x = swing_value(tc, swing_[0], tl, 0, m.px - x, m.vpx, t, &o[2]);
  v.swing_y = swing_value(tc, swing_[1], tl, 1, m.py - y, m.vpy, t, &o[3]);
  v.swing_z = swing_value(tc, swing_[2], tl, 2, m.pz, m.vpz, t, &o[4]);
  if (oor != nullptr) *oor = pack_oor(o);
  return v;
}

Status Coordinator::step(const CoordinatorInputs& in, CoordinatorWorkspace& ws,
                         CoordinatorOutputs& out) const noexcept {
  out.status = Status::kNotReady;
  out.x_td_latched = false;
  out.latched_t_td_s = 0.0;
  if (!ready_) return out.status;
  if (in.sagittal_index < 0 || in.sagittal_index >= num_sagittal_) {
    out.status = Status::kInvalidArgument;
    return out.status;
  }
  const bool finite_in = finite_all(in.c_m, 2) && finite_all(in.cdot_mps, 2) &&
                         (in.phase == Phase::kDoubleSupport ||
                          (finite_all(in.p_swing_m, 3) && finite_all(in.pdot_swing_mps, 3)));
  Status st = Status::kNonFinite;
  if (finite_in) st = in.phase == Phase::kSingleSupport ? step_single(in, ws, out) : step_double(in, out);
  const bool finite_out = std::isfinite(out.cddot_des_mps2[0]) && std::isfinite(out.cddot_des_mps2[1]) &&
                          finite_all(out.pddot_swing_des_mps2, 3) && std::isfinite(out.t_decision_s) &&
                          std::isfinite(out.x_td_m) && std::isfinite(out.y_td_m);
  if (!finite_in || !finite_out) {
    // The safe command: no acceleration demand; the caller latches the fault.
    out.cddot_des_mps2[0] = out.cddot_des_mps2[1] = 0.0;
    out.pddot_swing_des_mps2[0] = out.pddot_swing_des_mps2[1] = out.pddot_swing_des_mps2[2] = 0.0;
    out.tau_x_Nm = out.tau_y_Nm = 0.0;
    out.transition_due = false;
    st = Status::kNonFinite;
  }
  out.status = st;
  return st;
}

// Each swing axis' acceleration and value at the decision: the analytic
// terminal controller, or the swing tables.
void Coordinator::swing_controls(const MirroredState& m, const TerminalTails& tl, const Decision& d,
                                 bool terminal, float (&acc)[3], float (&val)[3],
                                 bool (&oor)[5]) const noexcept {
  const TerminalSwingConfig& tc = cfg_.terminal_swing;
  const float e[3] = {m.px - d.x, m.py - d.y, m.pz};
  const float v[3] = {m.vpx, m.vpy, m.vpz};
  for (int a = 0; a < 3; ++a) {
    if (terminal) {
      acc[a] = policy::terminal_accel(tc, a, e[a], v[a], d.t);
      val[a] = terminal_value(tc, tl, a, e[a], v[a], d.t);
      continue;
    }
    const float x3[3] = {e[a], v[a], d.t};
    const Stencil<3> s3 = swing_[a].locate(x3);
    oor[2 + a] |= s3.out_of_range;
    val[a] = swing_[a].sample(0, s3);
    acc[a] = swing_[a].sample(1, s3);
  }
}

Status Coordinator::step_single(const CoordinatorInputs& in, CoordinatorWorkspace& ws,
                                CoordinatorOutputs& out) const noexcept {
  const TerminalSwingConfig& tc = cfg_.terminal_swing;
  const float s = sign_of(in.stance);
  const MirroredState m = mirror(in);
  const Sag& S = sag_[in.sagittal_index];
  bool o[5] = {false, false, false, false, false};
  const TerminalTails tl = terminal_tails(tc, swing_, {m.vpx, m.vpy, m.vpz}, m.pz, &o[2]);
  Decision d;
  if (cfg_.search == CoordinatorConfig::Search::kFits) {
    d = fits_single(m, S, tl, s, ws, out, o);
  } else {
    d = scan_single(m, S, tl, s, static_cast<float>(in.max_step_ahead_of_com_m),
                    static_cast<float>(in.max_swing_speed_mps), ws, out);
    const float kz[2] = {m.pz, m.vpz};
    o[4] |= swing_[2].locate_leading(kz).out_of_range;
  }

  // Controls from each policy at the decision.
  const float xs[4] = {m.cx, m.vx, d.t, d.x};
  const Stencil<4> s4 = S.single.locate(xs);
  const float vs = S.single.sample(0, s4);
  const float tau_y = S.single.sample(1, s4);
  const float xr[4] = {m.cy, m.vy, d.t, d.y};
  const Stencil<4> r4 = cor_single_.locate(xr);
  const float vr = cor_single_.sample(0, r4);
  const float tau_x_m = cor_single_.sample(1, r4);
  o[0] |= s4.out_of_range;
  o[1] |= r4.out_of_range;

  const bool terminal = d.t < static_cast<float>(tc.start_s);
  float acc[3], val[3];
  swing_controls(m, tl, d, terminal, acc, val, o);

  const double mh = cfg_.mass_kg * cfg_.lipm_height_m;
  const double w2 = cfg_.omega_sq_1ps2;
  out.phase = Phase::kSingleSupport;
  out.tau_y_Nm = tau_y;
  out.tau_x_Nm = s * tau_x_m;
  out.cddot_des_mps2[0] = w2 * m.cx + tau_y / mh;
  out.cddot_des_mps2[1] = s * (w2 * m.cy + tau_x_m / mh);
  out.pddot_swing_des_mps2[0] = acc[0];
  out.pddot_swing_des_mps2[1] = s * acc[1];
  out.pddot_swing_des_mps2[2] = acc[2];
  out.t_decision_s = d.t;
  out.x_td_m = d.x;
  out.y_td_m = s * d.y;
  out.transition_due = d.t <= static_cast<float>(cfg_.transition_threshold_s);
  out.terminal_swing = terminal;
  out.values = SubsystemValues{vs, vr, val[0], val[1], val[2]};
  // The caller's sagittal touchdown-place latch: x_td* held, the swing x on the
  // terminal controller to it (y and z stay the search's).
  if (in.latch_x_td_below_s > 0.0) {
    bool held = in.latched_x_td_valid;
    double x_held = in.latched_x_td_m, t_held = in.latched_t_td_s;
    if (!held && out.t_decision_s < in.latch_x_td_below_s) {
      held = true;
      x_held = out.x_td_m;
      t_held = in.now_s + out.t_decision_s;
    }
    if (held) {
      const double T = std::max(t_held - in.now_s, out.t_decision_s);
      out.pddot_swing_des_mps2[0] =
          terminal_accel(0, static_cast<float>(in.p_swing_m[0] - x_held),
                         static_cast<float>(in.pdot_swing_mps[0]), static_cast<float>(T));
      out.x_td_m = x_held;
      out.x_td_latched = true;
      out.latched_t_td_s = t_held;
    }
  }
  out.out_of_range = pack_oor(o);
  return out.out_of_range != 0 ? Status::kOutOfRange : Status::kOk;
}

// The latest lift-off allowed (see CoordinatorInputs::time_in_phase_s): the t_t
// clock counts down from touchdown as the tables assume. A set whose double
// support axis is shorter than the samples' caps the double support at its own axis.
float Coordinator::lift_off_cap(const Sag& S, double time_in_phase_s, float* t_top) const noexcept {
  *t_top = std::fmin(dt_samples_[num_dt_ - 1], S.dbl.axis_max(2));
  if (!(time_in_phase_s >= 0.0)) return *t_top;
  const float t_cap = *t_top - static_cast<float>(time_in_phase_s);
  return t_cap < dt_samples_[0] ? dt_samples_[0] : t_cap;
}

float Coordinator::search_double(const Sag& S, const Stencil<3>& ss, const Stencil<3>& sr,
                                 double time_in_phase_s, CoordinatorOutputs& out) const noexcept {
  const auto value_at_t = [&](float t) {
    return S.dbl.sample_sweep(0, ss.base, ss.frac, S.dbl.axis_pos(2, t)) +
           cor_double_.sample_sweep(0, sr.base, sr.frac, cor_double_.axis_pos(2, t));
  };
  const int K = num_dt_;
  float t_top;
  const float t_cap = lift_off_cap(S, time_in_phase_s, &t_top);
  int kbest = 0;
  float best = INFINITY;
  for (int k = 0; k < K; ++k) {
    const float vs = S.dbl.sample_sweep(0, ss.base, ss.frac, S.dbl_t[k]);
    const float vr = cor_double_.sample_sweep(0, sr.base, sr.frac, cor_dbl_t_[k]);
    detail::record_sample(out, k, dt_samples_[k], {vs + vr, 0.0f, 0.0f, vs, vr, 0.0f, 0.0f, 0.0f}, 1.0f);
    if (dt_samples_[k] <= t_cap && vs + vr < best) {
      best = vs + vr;
      kbest = k;
    }
  }
  out.num_samples = K;
  float t_best = dt_samples_[kbest];
  // The cap between two samples: the cap itself is a candidate too.
  if (t_cap < t_top && t_cap > dt_samples_[kbest])
    if (const float v = value_at_t(t_cap); v < best) return t_cap;
  const bool parabolic = cfg_.refine.mode == CoordinatorConfig::Refinement::Mode::kParabolic;
  float delta = 0.0f;
  if (parabolic && kbest > 0 && kbest + 1 < K &&
      detail::parabolic_vertex(out.total_value[kbest - 1], out.total_value[kbest], out.total_value[kbest + 1],
                               &delta)) {
    t_best = dt_samples_[kbest] + delta * (dt_samples_[1] - dt_samples_[0]);
    if (t_best > t_cap) t_best = t_cap;
  }
  if (!parabolic && cfg_.refine.subdivisions > 0)
    detail::subsample_refine(dt_samples_.data(), K, kbest, cfg_.refine.subdivisions,
                             [&](float t, int, float) {
                               if (t > t_cap) return false;
                               if (const float v = value_at_t(t); v < best) {
                                 best = v;
                                 t_best = t;
                               }
                               return true;
                             });
  return t_best;
}

Status Coordinator::step_double(const CoordinatorInputs& in, CoordinatorOutputs& out) const noexcept {
  const float s = sign_of(in.stance);
  const MirroredState m = mirror(in);
  const Sag& S = sag_[in.sagittal_index];
  const float ks[2] = {m.cx, m.vx};
  const Stencil<3> ss = S.dbl.locate_leading(ks);
  const float kr[2] = {m.cy, m.vy};
  const Stencil<3> sr = cor_double_.locate_leading(kr);
  const float t_best = search_double(S, ss, sr, in.time_in_phase_s, out);

  const AxisPos ps = S.dbl.axis_pos(2, t_best), pr = cor_double_.axis_pos(2, t_best);
  const float vs = S.dbl.sample_sweep(0, ss.base, ss.frac, ps);
  const float tau_y = S.dbl.sample_sweep(1, ss.base, ss.frac, ps);
  const float vr = cor_double_.sample_sweep(0, sr.base, sr.frac, pr);
  const float tau_x_m = cor_double_.sample_sweep(1, sr.base, sr.frac, pr);

  const double mh = cfg_.mass_kg * cfg_.lipm_height_m;
  out.phase = Phase::kDoubleSupport;
  out.tau_y_Nm = tau_y;
  out.tau_x_Nm = s * tau_x_m;
  out.cddot_des_mps2[0] = tau_y / mh;
  out.cddot_des_mps2[1] = s * tau_x_m / mh;
  out.pddot_swing_des_mps2[0] = out.pddot_swing_des_mps2[1] = out.pddot_swing_des_mps2[2] = 0.0;
  out.t_decision_s = t_best;
  out.x_td_m = 0.0;
  out.y_td_m = 0.0;
  out.transition_due = t_best <= static_cast<float>(cfg_.transition_threshold_s);
  out.terminal_swing = false;
  out.values = SubsystemValues{vs, vr, 0.0f, 0.0f, 0.0f};
  out.out_of_range = pack_oor({ss.out_of_range, sr.out_of_range, false, false, false});
  return out.out_of_range != 0 ? Status::kOutOfRange : Status::kOk;
}

}  // namespace stride::core::policy
