// kTableScan: the exact minimum of the interpolated sum of the five full
// tables over the t_td samples (CoordinatorConfig::Search), its row kernels
// and the prefetch of the rows it reads.
#include <cmath>
#include <cstddef>

#include "search_common.h"
#include "stride/core/policy/coordinator.h"

namespace stride::core::policy {

using detail::SampleValues;
using detail::ScanAxis;

namespace {

// --- Software prefetch of the table regions the scan reads: a phase's tables
// go cold while the other phase runs, and the scan reads them as a few hundred
// short rows whose addresses it knows up front; issued together, the misses
// overlap instead of stalling one by one. A hint only: results are unchanged.
constexpr std::size_t kCacheLineBytes = 64;

void prefetch_bytes(const void* p, std::size_t bytes) noexcept {
  const char* c = static_cast<const char*>(p);
#if defined(__GNUC__) || defined(__clang__)
  for (std::size_t o = 0; o < bytes; o += kCacheLineBytes) __builtin_prefetch(c + o, 0, 3);
  if (bytes > 0) __builtin_prefetch(c + bytes - 1, 0, 3);
#else
  (void)c;
  (void)bytes;
#endif
}

std::size_t elem_bytes(const tables::FieldDesc& fd) noexcept {
  return fd.quant == tables::Quant::kFloat32 ? sizeof(float) : sizeof(std::int16_t);
}

// Field 0 of table g: the `count` elements from each of the four corners (i0, i1),
// (i0, i1 + 1), (i0 + 1, i1), (i0 + 1, i1 + 1) of its first two axes on.
template <int R>
void prefetch_corners(const GridTable<R>& g, std::uint32_t i0, std::uint32_t i1, std::size_t count) noexcept {
  const tables::FieldDesc& fd = g.view().fields[0];
  const std::size_t e = elem_bytes(fd);
  const char* d = static_cast<const char*>(g.view().field_data[0]);
  for (std::uint32_t a = 0; a < 2; ++a)
    for (std::uint32_t b = 0; b < 2; ++b)
      prefetch_bytes(d + e * ((i0 + a) * g.stride(0) + (i1 + b) * g.stride(1)), e * count);
}

// The swing table's e rows e0 .. e0 + ne - 1 at velocity cell pv, over all t.
void prefetch_swing_rows(const GridTable<3>& g, const ScanAxis& a, const AxisPos& pv) noexcept {
  const std::size_t e = elem_bytes(g.view().fields[0]);
  const char* d = static_cast<const char*>(g.view().field_data[0]);
  for (int i = 0; i < a.ne; ++i)
    prefetch_bytes(d + e * (static_cast<std::size_t>(a.e0 + i) * g.stride(0) + pv.i * g.stride(1)),
                   e * (g.stride(1) + g.n(2)));  // both v corners: rows pv.i and pv.i + 1 are adjacent
}

// --- Row kernels: field 0 of a table along one axis, for a fixed state.

// f(data + base, scale, offset) on field 0 of g, typed by its storage.
template <int R, typename F>
void with_field0(const GridTable<R>& g, std::size_t base, F&& f) noexcept {
  const tables::FieldDesc& fd = g.view().fields[0];
  if (fd.quant == tables::Quant::kFloat32)
    f(static_cast<const float*>(g.view().field_data[0]) + base, 1.0f, 0.0f);
  else
    f(static_cast<const std::int16_t*>(g.view().field_data[0]) + base, fd.scale, fd.offset);
}

// Rank-4 stance table along its last axis (all n nodes), bilinear in axes 0, 1
// (fractions f0, f1; d at the lower corner of axes 0..2) and linear in axis 2 (t).
// Written for the vectoriser (see CMakeLists.txt): no aliasing, no branches inside.
template <typename T>
void stance_row(const T* __restrict d, std::size_t s0, std::size_t s1, std::size_t s2, int n, float f0,
                float f1, float ft, float scale, float offset, float* __restrict out) noexcept {
  const float w11 = f0 * f1, w10 = f0 - w11, w01 = f1 - w11, w00 = 1.0f - f0 - f1 + w11;
  const T* __restrict a = d;
  const T* __restrict b = d + s1;
  const T* __restrict c = d + s0;
  const T* __restrict e = d + s0 + s1;
  if (ft == 0.0f) {
    const float k00 = scale * w00, k01 = scale * w01, k10 = scale * w10, k11 = scale * w11;
    for (int j = 0; j < n; ++j)
      out[j] = offset + k00 * static_cast<float>(a[j]) + k01 * static_cast<float>(b[j]) +
               k10 * static_cast<float>(c[j]) + k11 * static_cast<float>(e[j]);
    return;
  }
  const float g = 1.0f - ft;
  const float k00 = scale * g * w00, k01 = scale * g * w01, k10 = scale * g * w10, k11 = scale * g * w11;
  const float h00 = scale * ft * w00, h01 = scale * ft * w01, h10 = scale * ft * w10, h11 = scale * ft * w11;
  for (int j = 0; j < n; ++j)
    out[j] = offset + k00 * static_cast<float>(a[j]) + k01 * static_cast<float>(b[j]) +
             k10 * static_cast<float>(c[j]) + k11 * static_cast<float>(e[j]) +
             h00 * static_cast<float>(a[j + s2]) + h01 * static_cast<float>(b[j + s2]) +
             h10 * static_cast<float>(c[j + s2]) + h11 * static_cast<float>(e[j + s2]);
}

void stance_row(const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, const AxisPos& pt,
                float* out) noexcept {
  const std::size_t base = p0.i * g.stride(0) + p1.i * g.stride(1) + pt.i * g.stride(2);
  const int n = static_cast<int>(g.n(3));
  with_field0(g, base, [&](const auto* d, float scale, float offset) {
    stance_row(d, g.stride(0), g.stride(1), g.stride(2), n, p0.f, p1.f, pt.f, scale, offset, out);
  });
}

// Rank-3 table {a, b, t} along t (all nodes), bilinear in a, b.
void t_row(const GridTable<3>& g, const AxisPos& p0, const AxisPos& p1, float* out) noexcept {
  const std::size_t base = p0.i * g.stride(0) + p1.i * g.stride(1);
  const int n = static_cast<int>(g.n(2));
  with_field0(g, base, [&](const auto* d, float scale, float offset) {
    stance_row(d, g.stride(0), g.stride(1), 0, n, p0.f, p1.f, 0.0f, scale, offset, out);
  });
}

// Rank-3 swing table {e, v, t} at e nodes e0 .. e0 + ne - 1, linear in v and t.
template <typename T>
void swing_row(const T* __restrict d, std::size_t s0, std::size_t s1, std::size_t s2, int ne, float fv,
               float ft, float scale, float offset, float* __restrict out) noexcept {
  if (ft == 0.0f) {  // at a t node (every table-region sample but the terminal start): two reads per node
    const float k0 = scale * (1.0f - fv), k1 = scale * fv;
    for (int i = 0; i < ne; ++i) {
      const T* __restrict p = d + static_cast<std::size_t>(i) * s0;
      out[i] = offset + k0 * static_cast<float>(p[0]) + k1 * static_cast<float>(p[s1]);
    }
    return;
  }
  const float k00 = scale * (1.0f - fv) * (1.0f - ft), k01 = scale * fv * (1.0f - ft);
  const float k10 = scale * (1.0f - fv) * ft, k11 = scale * fv * ft;
  for (int i = 0; i < ne; ++i) {
    const T* __restrict p = d + static_cast<std::size_t>(i) * s0;
    out[i] = offset + k00 * static_cast<float>(p[0]) + k01 * static_cast<float>(p[s1]) +
             k10 * static_cast<float>(p[s2]) + k11 * static_cast<float>(p[s1 + s2]);
  }
}

void swing_row(const GridTable<3>& g, int e0, int ne, const AxisPos& pv, const AxisPos& pt,
               float* out) noexcept {
  const std::size_t base =
      static_cast<std::size_t>(e0) * g.stride(0) + pv.i * g.stride(1) + pt.i * g.stride(2);
  with_field0(g, base, [&](const auto* d, float scale, float offset) {
    swing_row(d, g.stride(0), g.stride(1), g.stride(2), ne, pv.f, pt.f, scale, offset, out);
  });
}

// Breakpoints of u -> V_stance(u) + V_swing(p - u) for one cycle: the decision
// nodes u_j (positions p - u_j on the swing e axis) and the swing e nodes whose
// u = p - e lies strictly inside the decision range (positions on the u axis).
void setup_axis(const GridTable<4>& st, const GridTable<3>& sw, float p, ScanAxis& a) noexcept {
  a.n_u = static_cast<int>(st.n(3));
  int e0 = static_cast<int>(sw.n(0)), e1 = 0;
  for (int j = 0; j < a.n_u; ++j) {
    const AxisPos pe = sw.axis_pos(0, p - st.axis_value(3, static_cast<std::uint32_t>(j)));
    const int i = static_cast<int>(pe.i);
    if (i < e0) e0 = i;
    if (i + 1 > e1) e1 = i + 1;
    a.ie[j] = static_cast<std::uint8_t>(i);  // absolute for now
    a.fe[j] = pe.f;
  }
  for (int j = 0; j < a.n_u; ++j) a.ie[j] = static_cast<std::uint8_t>(a.ie[j] - e0);
  a.e0 = e0;
  a.ne = e1 - e0 + 1;
  const float lo = st.axis_min(3), hi = st.axis_max(3);
  int nb = 0;
  for (int i = e0; i <= e1; ++i) {
    const float u = p - sw.axis_value(0, static_cast<std::uint32_t>(i));
    if (!(u > lo && u < hi)) continue;
    const AxisPos pu = st.axis_pos(3, u);
    a.bi[nb] = static_cast<std::uint8_t>(i - e0);
    a.bj[nb] = static_cast<std::uint8_t>(pu.i);
    a.bf[nb] = pu.f;
    ++nb;
  }
  a.nb = nb;
}

// A decision axis: u nodes u_min + j u_step; swing e nodes e_min + i e_step.
struct AxisGrid {
  float u_min, u_step, e_min, e_step;
};

// Exact minimum over u of the piecewise-linear stance[] (on the u nodes) plus the
// piecewise-linear swing[] (on the e nodes): every breakpoint. *u_out = argmin,
// parts in *vs, *vw. Branch-free loops (the argmin by selects), parts recomputed once.
float min_table(const ScanAxis& a, const float* __restrict st, const AxisGrid& g, float p, float* u_out,
                float* vs, float* vw) noexcept {
  const float* __restrict sw = a.swing.data();
  float best = INFINITY;
  int bj = 0;
  for (int j = 0; j < a.n_u; ++j) {
    const int i = a.ie[j];
    const float v = st[j] + (sw[i] + a.fe[j] * (sw[i + 1] - sw[i]));
    const bool lt = v < best;
    best = lt ? v : best;
    bj = lt ? j : bj;
  }
  float bestb = INFINITY;
  int bb = 0;
  for (int b = 0; b < a.nb; ++b) {
    const int j = a.bj[b];
    const float v = (st[j] + a.bf[b] * (st[j + 1] - st[j])) + sw[a.bi[b]];
    const bool lt = v < bestb;
    bestb = lt ? v : bestb;
    bb = lt ? b : bb;
  }
  if (bestb < best) {
    const int j = a.bj[bb];
    *vs = st[j] + a.bf[bb] * (st[j + 1] - st[j]);
    *vw = sw[a.bi[bb]];
    *u_out = p - (g.e_min + g.e_step * static_cast<float>(a.e0 + a.bi[bb]));
    return bestb;
  }
  const int i = a.ie[bj];
  *vs = st[bj];
  *vw = sw[i] + a.fe[bj] * (sw[i + 1] - sw[i]);
  *u_out = g.u_min + g.u_step * static_cast<float>(bj);
  return best;
}

// Exact minimum over u of stance st[] (piecewise linear) plus min(q(u), cap),
// q(u) = c0 + A (u - uc)^2 (the analytic terminal swing value; cap <= 0: none):
// the nodes (which also hold the minimum of stance + cap) and, inside each cell
// (stance linear, q convex), the stationary point clamped to the cell. Two
// passes: candidate values (straight-line, vectorisable), then the argmin.
float min_terminal(int n, const float* __restrict st, float u_min, float u_step, float c0, float A, float uc,
                   float cap, float* u_out, float* vs, float* vw) noexcept {
  const float capv = cap > 0.0f ? cap : INFINITY;
  const float inv2A = A > 0.0f ? 0.5f / A : 0.0f;
  const float inv_h = 1.0f / u_step;
  float val[2 * kMaxScanNodes];
  float uu[2 * kMaxScanNodes];
  float ss[2 * kMaxScanNodes];
  for (int j = 0; j < n; ++j) {
    const float u = u_min + u_step * static_cast<float>(j);
    const float q0 = c0 + A * (u - uc) * (u - uc);
    val[j] = st[j] + (q0 < capv ? q0 : capv);
    uu[j] = u;
    ss[j] = st[j];
  }
  for (int j = 0; j + 1 < n; ++j) {
    const float sl = (st[j + 1] - st[j]) * inv_h;
    const float u0 = u_min + u_step * static_cast<float>(j);
    float u = uc - sl * inv2A;
    u = u < u0 ? u0 : u;
    u = u > u0 + u_step ? u0 + u_step : u;
    const float sv = st[j] + sl * (u - u0);
    const float q0 = c0 + A * (u - uc) * (u - uc);
    val[n + j] = sv + (q0 < capv ? q0 : capv);
    uu[n + j] = u;
    ss[n + j] = sv;
  }
  const int m = 2 * n - 1;
  float best = INFINITY;
  int bi = 0;
  for (int i = 0; i < m; ++i) {
    const bool lt = val[i] < best;
    best = lt ? val[i] : best;
    bi = lt ? i : bi;
  }
  *u_out = uu[bi];
  *vs = ss[bi];
  *vw = best - ss[bi];
  return best;
}

// The stance row (all decision nodes) at t node i: computed once per cycle into
// one of the axis' two cached slots (the slot holding node `keep` is kept).
const float* node_row(const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, int i, int keep,
                      ScanAxis& a) noexcept {
  if (a.node_idx[0] == i) return a.node_row[0].data();
  if (a.node_idx[1] == i) return a.node_row[1].data();
  const int slot = a.node_idx[0] == keep ? 1 : 0;
  AxisPos pn;
  pn.i = static_cast<std::uint32_t>(i);
  if (pn.i > g.n(2) - 2) {  // the last node: the upper corner of the last cell
    pn.i = g.n(2) - 2;
    pn.f = 1.0f;
  }
  stance_row(g, p0, p1, pn, a.node_row[slot].data());
  a.node_idx[slot] = i;
  return a.node_row[slot].data();
}

// The stance row at t position pt: a node row, or between nodes (the terminal
// samples, the terminal start, the refinement) interpolated from two.
const float* row_at(const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, const AxisPos& pt,
                    ScanAxis& a) noexcept {
  const int i = static_cast<int>(pt.i);
  const float* r0 = node_row(g, p0, p1, i, -2, a);
  if (pt.f == 0.0f) return r0;
  const float* r1 = node_row(g, p0, p1, i + 1, i, a);
  float* o = a.stance.data();
  const int n = static_cast<int>(g.n(3));
  for (int j = 0; j < n; ++j) o[j] = r0[j] + pt.f * (r1[j] - r0[j]);
  return o;
}

}  // namespace

struct Coordinator::ScanPass {
  const Coordinator& c;
  const TerminalSwingConfig& tc;
  const MirroredState& m;
  const Sag& S;
  const TerminalTails& tl;
  float s, reach;
  float swing_speed;  // CoordinatorInputs::max_swing_speed_mps
  ScanAxis& ax;
  ScanAxis& ay;
  CoordinatorOutputs& out;
  // Per cycle: the state's positions on each table's state axes.
  AxisPos sc, sv, rc, rv, xv, yv;
  AxisGrid gx, gy;
  float zrow[kMaxTdSamples];  // V_z at every t node of its table

  ScanPass(const Coordinator& c_, const MirroredState& m_, const Sag& S_, const TerminalTails& tl_, float s_,
           float reach_, float swing_speed_, CoordinatorWorkspace& ws, CoordinatorOutputs& out_) noexcept
      : c(c_),
        tc(c_.cfg_.terminal_swing),
        m(m_),
        S(S_),
        tl(tl_),
        s(s_),
        reach(reach_),
        swing_speed(swing_speed_),
        ax(ws.scan[0]),
        ay(ws.scan[1]),
        out(out_) {
    sc = S.single.axis_pos(0, m.cx);
    sv = S.single.axis_pos(1, m.vx);
    rc = c.cor_single_.axis_pos(0, m.cy);
    rv = c.cor_single_.axis_pos(1, m.vy);
    xv = c.swing_[0].axis_pos(1, m.vpx);
    yv = c.swing_[1].axis_pos(1, m.vpy);
    t_row(c.swing_[2], c.swing_[2].axis_pos(0, m.pz), c.swing_[2].axis_pos(1, m.vpz), zrow);
    setup_axis(S.single, c.swing_[0], m.px, ax);
    setup_axis(c.cor_single_, c.swing_[1], m.py, ay);
    if (c.cfg_.scan.prefetch) prefetch();
    gx = {S.single.axis_min(3), S.single.axis_step(3), c.swing_[0].axis_min(0), c.swing_[0].axis_step(0)};
    gy = {c.cor_single_.axis_min(3), c.cor_single_.axis_step(3), c.swing_[1].axis_min(0),
          c.swing_[1].axis_step(0)};
    ax.node_idx = {-1, -1};
    ay.node_idx = {-1, -1};
  }

  // Everything the scan reads of field 0: the stance tables' (c, cdot) corners
  // over all t_td and x_td, the swing tables' e rows over all t_td.
  void prefetch() const noexcept {
    prefetch_corners(S.single, sc.i, sv.i, S.single.n(2) * S.single.n(3));
    prefetch_corners(c.cor_single_, rc.i, rv.i, c.cor_single_.n(2) * c.cor_single_.n(3));
    prefetch_swing_rows(c.swing_[0], ax, xv);
    prefetch_swing_rows(c.swing_[1], ay, yv);
  }

  // The stance row with x_td beyond the leg's reach from the CoM at t, or beyond
  // what the swing foot covers by t at the mean swing speed bound, penalised.
  [[nodiscard]] const float* reach_bounded(const float* stx, float t) const noexcept {
    const float penalty = static_cast<float>(c.cfg_.scan.reach_penalty);
    const float w2f = static_cast<float>(c.cfg_.omega_sq_1ps2);
    float xr = reach > 0.0f ? m.cx + m.vx * t + 0.5f * w2f * m.cx * t * t + reach : INFINITY;
    if (swing_speed > 0.0f) xr = std::fmin(xr, m.px + swing_speed * t);
    float* b = ax.bounded.data();
    for (int j = 0; j < ax.n_u; ++j)
      b[j] = stx[j] + ((gx.u_min + gx.u_step * static_cast<float>(j)) > xr ? penalty : 0.0f);
    return b;
  }

  // The exact minimum over x_td and y_td at one t (positions on each table's t axis).
  SampleValues at(float t, const AxisPos& ps, const AxisPos& pr, const AxisPos& px, const AxisPos& py,
                  const AxisPos& pz) noexcept {
    SampleValues r{};
    const float* stx = row_at(S.single, sc, sv, ps, ax);
    const float* sty = row_at(c.cor_single_, rc, rv, pr, ay);
    if (reach > 0.0f || swing_speed > 0.0f) stx = reach_bounded(stx, t);
    if (t < static_cast<float>(tc.start_s)) {
      const float capv = static_cast<float>(tc.value_cap);
      const Parabola qx = policy::terminal_parabola(tc, 0, m.vpx, t),
                     qy = policy::terminal_parabola(tc, 1, m.vpy, t);
      // In u = x_td: e = p - u, so q(u) = v0 + a (u - (p - e0))^2.
      const float bx = min_terminal(ax.n_u, stx, gx.u_min, gx.u_step, tl.v[0] + qx.v0, qx.a, m.px - qx.u0,
                                    capv, &r.x, &r.vs, &r.vx);
      const float by = min_terminal(ay.n_u, sty, gy.u_min, gy.u_step, tl.v[1] + qy.v0, qy.a, m.py - qy.u0,
                                    capv, &r.y, &r.vr, &r.vy);
      r.vz = terminal_value(tc, tl, 2, m.pz, m.vpz, t);
      r.total = bx + by + r.vz;
      return r;
    }
    swing_row(c.swing_[0], ax.e0, ax.ne, xv, px, ax.swing.data());
    swing_row(c.swing_[1], ay.e0, ay.ne, yv, py, ay.swing.data());
    const float bx = min_table(ax, stx, gx, m.px, &r.x, &r.vs, &r.vx);
    const float by = min_table(ay, sty, gy, m.py, &r.y, &r.vr, &r.vy);
    r.vz = zrow[pz.i] + pz.f * (zrow[pz.i + 1] - zrow[pz.i]);
    r.total = bx + by + r.vz;
    return r;
  }

  // Every scan sample into the per-t outputs; returns the best, its value in *best.
  int scan_samples(float* best) noexcept {
    int kb = 0;
    *best = INFINITY;
    for (int k = 0; k < c.num_scan_; ++k) {
      const float t = c.scan_samples_[k];
      const SampleValues r = at(t, S.scan_t[k], c.scan_cor_t_[k], c.scan_swing_t_[0][k],
                                c.scan_swing_t_[1][k], c.scan_swing_t_[2][k]);
      detail::record_sample(out, k, t, r, s);
      if (r.total < *best) {
        *best = r.total;
        kb = k;
      }
    }
    out.num_samples = c.num_scan_;
    return kb;
  }

  // The vertex of the parabola through the best sample kb and its neighbours
  // (uneven spacing), evaluated exactly; kept if within Refinement::accept of best.
  [[nodiscard]] Decision refine(int kb, float best) noexcept {
    Decision d{c.scan_samples_[kb], out.x_td_star_m[kb], s * out.y_td_star_m[kb]};
    if (!c.cfg_.scan.refine || kb == 0 || kb + 1 >= c.num_scan_) return d;
    const float t0 = c.scan_samples_[kb - 1], t1 = d.t, t2 = c.scan_samples_[kb + 1];
    const float g0 = out.total_value[kb - 1], g1 = best, g2 = out.total_value[kb + 1];
    const float a = (t1 - t0) * (g1 - g2), b = (t1 - t2) * (g1 - g0);
    const float den = a - b;
    if (den == 0.0f) return d;
    const float tr = t1 - 0.5f * ((t1 - t0) * a - (t1 - t2) * b) / den;
    if (!(tr > t0 && tr < t2 && std::fabs(tr - t1) > 1e-4f)) return d;
    const SampleValues r =
        at(tr, S.single.axis_pos(2, tr), c.cor_single_.axis_pos(2, tr), c.swing_[0].axis_pos(2, tr),
           c.swing_[1].axis_pos(2, tr), c.swing_[2].axis_pos(2, tr));
    if (r.total <= best + static_cast<float>(c.cfg_.refine.accept)) d = Decision{tr, r.x, r.y};
    return d;
  }
};

Coordinator::Decision Coordinator::scan_single(const MirroredState& m, const Sag& S, const TerminalTails& tl,
                                               float s, float reach_m, float swing_speed_mps,
                                               CoordinatorWorkspace& ws,
                                               CoordinatorOutputs& out) const noexcept {
  ScanPass p(*this, m, S, tl, s, reach_m, swing_speed_mps, ws, out);
  float best;
  const int kb = p.scan_samples(&best);
  return p.refine(kb, best);
}

}  // namespace stride::core::policy
