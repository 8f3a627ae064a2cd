// kFits: the paper's single-support search (IV-A-2) on the parabolic fits,
// with the candidates re-ranked, t_td refined and x_td, y_td polished on the
// full tables.
#include <cmath>

#include "search_common.h"
#include "stride/core/policy/coordinator.h"

namespace stride::core::policy {

using detail::clampf;
using detail::SampleValues;

namespace {

// The fits summed at one t: x_td* is the vertex of V_s + V_x, y_td* of V_r + V_y
// (clamped to the decision ranges), V_z added.
SampleValues combine(const Parabola& ps, const Parabola& px, const Parabola& pr, const Parabola& py, float vz,
                     float xlo, float xhi, float ylo, float yhi) noexcept {
  SampleValues c{};
  const Parabola X = add(ps, px);
  const Parabola Y = add(pr, py);
  c.x = clampf(X.u0, xlo, xhi);
  c.y = clampf(Y.u0, ylo, yhi);
  c.vs = ps.eval(c.x);
  c.vx = px.eval(c.x);
  c.vr = pr.eval(c.y);
  c.vy = py.eval(c.y);
  c.vz = vz;
  c.total = c.vs + c.vx + c.vr + c.vy + c.vz;
  return c;
}

Parabola lerp(const Parabola& a, const Parabola& b, float f) noexcept {
  return Parabola{a.v0 + f * (b.v0 - a.v0), a.u0 + f * (b.u0 - a.u0), a.a + f * (b.a - a.a)};
}

template <int R>
Parabola fit_at(const GridTable<R>& t, const Stencil<R>& s, AxisPos p) noexcept {
  Parabola q{t.sample_sweep(0, s.base, s.frac, p), t.sample_sweep(1, s.base, s.frac, p),
             t.sample_sweep(2, s.base, s.frac, p)};
  if (!(q.a > kMinCurvature)) q.a = kMinCurvature;
  return q;
}

// One pattern-search step of f from u by +-h within [lo, hi]: moves u and
// lowers *best on an improvement, else halves h.
template <typename F>
void pattern_step(F&& f, float lo, float hi, float& u, float& h, float* best) noexcept {
  const float up = clampf(u + h, lo, hi), um = clampf(u - h, lo, hi);
  const float vp = f(up), vm = f(um);
  if (vp < *best && vp <= vm) {
    *best = vp;
    u = up;
  } else if (vm < *best) {
    *best = vm;
    u = um;
  } else {
    h *= 0.5f;
  }
}

// u moved to the best of every node of g's last axis (clamped to [lo, hi]) if better than f(u).
template <typename F>
void best_node(F&& f, const GridTable<4>& g, float lo, float hi, float& u) noexcept {
  float bv = f(u);
  for (std::uint32_t i = 0; i < g.n(3); ++i) {
    const float ui = clampf(g.axis_value(3, i), lo, hi);
    const float v = f(ui);
    if (v < bv) {
      bv = v;
      u = ui;
    }
  }
}

}  // namespace

struct Coordinator::FitsPass {
  const Coordinator& c;
  const TerminalSwingConfig& tc;
  const CoordinatorConfig::FitsSearch& fc;
  const MirroredState& m;
  const Sag& S;
  const TerminalTails& tl;
  float s;
  CoordinatorWorkspace& ws;
  CoordinatorOutputs& out;
  float tsw, xlo, xhi, ylo, yhi;
  Stencil<3> ss, sr, sz;  // stencils over the state axes, shared by every t_td sample
  Stencil<2> sx, sy;

  FitsPass(const Coordinator& c_, const MirroredState& m_, const Sag& S_, const TerminalTails& tl_, float s_,
           CoordinatorWorkspace& ws_, CoordinatorOutputs& out_) noexcept
      : c(c_),
        tc(c_.cfg_.terminal_swing),
        fc(c_.cfg_.fits),
        m(m_),
        S(S_),
        tl(tl_),
        s(s_),
        ws(ws_),
        out(out_) {
    tsw = static_cast<float>(tc.start_s);
    xlo = S.single.axis_min(3);
    xhi = S.single.axis_max(3);
    ylo = c.cor_single_.axis_min(3);
    yhi = c.cor_single_.axis_max(3);
    const float ks[2] = {m.cx, m.vx};
    ss = S.fit.locate_leading(ks);
    const float kr[2] = {m.cy, m.vy};
    sr = c.cor_fit_.locate_leading(kr);
    sx = c.swing_fit_[0].locate_leading(&m.vpx);
    sy = c.swing_fit_[1].locate_leading(&m.vpy);
    const float kz[2] = {m.pz, m.vpz};
    sz = c.swing_[2].locate_leading(kz);
  }

  // Swing parabola in x_td (y_td) at sample k: x_td = p - e, so the vertex is p - e0.
  [[nodiscard]] Parabola swing_fit(int axis, float t, int k, const Stencil<2>& st, float p,
                                   float v) const noexcept {
    Parabola q;
    if (t < tsw) {
      q = policy::terminal_parabola(tc, axis, v, t);
      q.v0 += tl.v[axis];
    } else {
      q = fit_at(c.swing_fit_[axis], st, c.swing_fit_t_[axis][k]);
    }
    return Parabola{q.v0, p - q.u0, q.a};
  }

  [[nodiscard]] float z_value(float t, int k) const noexcept {
    if (t < tsw) return terminal_value(tc, tl, 2, m.pz, m.vpz, t);
    return c.swing_[2].sample_sweep(0, sz.base, sz.frac, c.swing_z_t_[k]);
  }

  // The 1-D search over the t_td samples: fills the workspace and the per-t
  // outputs; returns the best sample, its value in *best.
  int coarse_search(float* best) noexcept {
    int kbest = 0;
    *best = INFINITY;
    for (int k = 0; k < c.num_td_; ++k) {
      const float t = c.td_samples_[k];
      ws.fit_s[k] = fit_at(S.fit, ss, S.fit_t[k]);
      ws.fit_r[k] = fit_at(c.cor_fit_, sr, c.cor_fit_t_[k]);
      ws.fit_x[k] = swing_fit(0, t, k, sx, m.px, m.vpx);
      ws.fit_y[k] = swing_fit(1, t, k, sy, m.py, m.vpy);
      ws.vz[k] = z_value(t, k);
      const SampleValues v =
          combine(ws.fit_s[k], ws.fit_x[k], ws.fit_r[k], ws.fit_y[k], ws.vz[k], xlo, xhi, ylo, yhi);
      detail::record_sample(out, k, t, v, s);
      if (v.total < *best) {
        *best = v.total;
        kbest = k;
      }
    }
    out.num_samples = c.num_td_;
    return kbest;
  }

  // V_s + V_x at x_td = xv, V_r + V_y at y_td = yv (full tables, time t).
  [[nodiscard]] float fx(float t, float xv) const noexcept {
    const float xs[4] = {m.cx, m.vx, t, xv};
    return S.single.lookup(0, xs) + swing_value(tc, c.swing_[0], tl, 0, m.px - xv, m.vpx, t, nullptr);
  }
  [[nodiscard]] float fy(float t, float yv) const noexcept {
    const float xr[4] = {m.cy, m.vy, t, yv};
    return c.cor_single_.lookup(0, xr) + swing_value(tc, c.swing_[1], tl, 1, m.py - yv, m.vpy, t, nullptr);
  }

  // Pattern search for x_td and y_td on the full tables at time t (x enters only
  // V_s + V_x, y only V_r + V_y). Returns V_s + V_x + V_r + V_y at the result.
  float polish(float t, float& x, float& y, int iters) const noexcept {
    const auto f_x = [&](float xv) { return fx(t, xv); };
    const auto f_y = [&](float yv) { return fy(t, yv); };
    const float h0 = static_cast<float>(fc.polish_initial_step);
    float hx = h0 * S.single.axis_step(3), hy = h0 * c.cor_single_.axis_step(3);
    float bx = f_x(x), by = f_y(y);
    for (int it = 0; it < iters; ++it) {
      pattern_step(f_x, xlo, xhi, x, hx, &bx);
      pattern_step(f_y, ylo, yhi, y, hy, &by);
    }
    return bx + by;
  }

  // The `want` lowest local minima of the sampled sum, ascending, into cand; returns their number.
  [[nodiscard]] int lowest_minima(int* cand, int want) const noexcept {
    const int K = c.num_td_;
    const auto& tv = out.total_value;
    int nc = 0;
    for (int k = 0; k < K; ++k) {
      const bool lmin = (k == 0 || tv[k] <= tv[k - 1]) && (k == K - 1 || tv[k] <= tv[k + 1]);
      if (!lmin) continue;
      int pos = nc;
      while (pos > 0 && tv[cand[pos - 1]] > tv[k]) --pos;
      if (pos >= want) continue;
      const int last = nc < want ? nc : want - 1;
      for (int j = last; j > pos; --j) cand[j] = cand[j - 1];
      cand[pos] = k;
      if (nc < want) ++nc;
    }
    return nc;
  }

  // The best local minima of the fitted sum, and a sparse scan of the full
  // tables at the fits' x_td*(t), y_td*(t), re-ranked on the full tables: the
  // fits model each value by its curvature at the minimum, which misjudges the
  // trade-off between the strongly asymmetric stance values and the swing values.
  [[nodiscard]] int rerank_candidates(int kbest) const noexcept {
    constexpr int kMaxCand = 8;
    int cand[kMaxCand];
    const int nc = lowest_minima(cand, fc.num_candidates < kMaxCand ? fc.num_candidates : kMaxCand);
    float best_true = INFINITY;
    if (fc.true_scan_stride > 0) {
      for (int k = 0; k < c.num_td_; k += fc.true_scan_stride) {
        const float t = c.td_samples_[k];
        const float x = out.x_td_star_m[k], y = out.y_td_star_m[k] * s;
        const float xs4[4] = {m.cx, m.vx, t, x};
        const float xr4[4] = {m.cy, m.vy, t, y};
        const float v = S.single.lookup(0, xs4) + c.cor_single_.lookup(0, xr4) +
                        swing_value(tc, c.swing_[0], tl, 0, m.px - x, m.vpx, t, nullptr) +
                        swing_value(tc, c.swing_[1], tl, 1, m.py - y, m.vpy, t, nullptr) + ws.vz[k];
        if (v < best_true) {
          best_true = v;
          kbest = k;
        }
      }
    }
    for (int j = 0; j < nc; ++j) {
      const int k = cand[j];
      float x = out.x_td_star_m[k], y = out.y_td_star_m[k] * s;
      const float v = polish(c.td_samples_[k], x, y, fc.candidate_polish_iterations) + ws.vz[k];
      if (v < best_true) {
        best_true = v;
        kbest = k;
      }
    }
    return kbest;
  }

  // The fits (and terminal parabolas) at any t, interpolated between samples k0, k0 + 1.
  [[nodiscard]] SampleValues combined_at(float t, int k0, float f) const noexcept {
    Parabola px, py;
    float vz;
    if (t < tsw) {
      px = policy::terminal_parabola(tc, 0, m.vpx, t);
      px = Parabola{px.v0 + tl.v[0], m.px - px.u0, px.a};
      py = policy::terminal_parabola(tc, 1, m.vpy, t);
      py = Parabola{py.v0 + tl.v[1], m.py - py.u0, py.a};
      vz = terminal_value(tc, tl, 2, m.pz, m.vpz, t);
    } else {
      px = lerp(ws.fit_x[k0], ws.fit_x[k0 + 1], f);
      py = lerp(ws.fit_y[k0], ws.fit_y[k0 + 1], f);
      vz = ws.vz[k0] + f * (ws.vz[k0 + 1] - ws.vz[k0]);
    }
    return combine(lerp(ws.fit_s[k0], ws.fit_s[k0 + 1], f), px, lerp(ws.fit_r[k0], ws.fit_r[k0 + 1], f), py,
                   vz, xlo, xhi, ylo, yhi);
  }

  // t_td between the neighbours of sample kbest (value best): the parabola's
  // vertex or sub-samples (CoordinatorConfig::Refinement); the table fits are
  // linear in t between samples, the terminal parabolas exact.
  [[nodiscard]] Decision refine(int kbest, float best) const noexcept {
    const CoordinatorConfig::Refinement& rc = c.cfg_.refine;
    const float* td = c.td_samples_.data();
    const int K = c.num_td_;
    Decision d{td[kbest], out.x_td_star_m[kbest], out.y_td_star_m[kbest] * s};
    float delta = 0.0f;
    if (rc.mode == CoordinatorConfig::Refinement::Mode::kParabolic) {
      if (kbest > 0 && kbest + 1 < K &&
          detail::parabolic_vertex(out.total_value[kbest - 1], out.total_value[kbest],
                                   out.total_value[kbest + 1], &delta)) {
        const int k0 = delta < 0.0f ? kbest - 1 : kbest;
        const float f = delta < 0.0f ? 1.0f + delta : delta;
        const float t = td[k0] + f * (td[k0 + 1] - td[k0]);
        const SampleValues v = combined_at(t, k0, f);
        // Kept only where the minimum is a flat bottom: next to a kink (fall
        // plateaus, the terminal region) the vertex lands on the steep side.
        if (v.total <= best + static_cast<float>(rc.accept)) d = Decision{t, v.x, v.y};
      }
    } else if (rc.subdivisions > 0) {
      detail::subsample_refine(td, K, kbest, rc.subdivisions, [&](float t, int k0, float f) {
        const SampleValues v = combined_at(t, k0, f);
        if (v.total < best) {
          best = v.total;
          d = Decision{t, v.x, v.y};
        }
        return true;
      });
    }
    return d;
  }

  // Every x_td and y_td node of the full tables at d.t (global in x and y: the
  // fits' vertex can be far from the tables' minimum).
  void node_scan(Decision& d) const noexcept {
    best_node([&](float xv) { return fx(d.t, xv); }, S.single, xlo, xhi, d.x);
    best_node([&](float yv) { return fy(d.t, yv); }, c.cor_single_, ylo, yhi, d.y);
  }
};

Coordinator::Decision Coordinator::fits_single(const MirroredState& m, const Sag& S, const TerminalTails& tl,
                                               float s, CoordinatorWorkspace& ws, CoordinatorOutputs& out,
                                               bool (&oor)[5]) const noexcept {
  FitsPass p(*this, m, S, tl, s, ws, out);
  oor[0] |= p.ss.out_of_range;
  oor[1] |= p.sr.out_of_range;
  oor[2] |= p.sx.out_of_range;
  oor[3] |= p.sy.out_of_range;
  oor[4] |= p.sz.out_of_range;
  float best;
  int kbest = p.coarse_search(&best);
  if (cfg_.fits.num_candidates > 1 && cfg_.fits.polish_iterations > 0) {
    kbest = p.rerank_candidates(kbest);
    best = out.total_value[kbest];
  }
  Decision d = p.refine(kbest, best);
  if (cfg_.fits.node_scan) p.node_scan(d);
  if (cfg_.fits.polish_iterations > 0) (void)p.polish(d.t, d.x, d.y, cfg_.fits.polish_iterations);
  return d;
}

}  // namespace stride::core::policy
