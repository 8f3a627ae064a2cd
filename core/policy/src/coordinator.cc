#include "stride/core/policy/coordinator.h"

#include <algorithm>
#include <cmath>

namespace stride::core::policy {

namespace {

constexpr float clampf(float v, float lo, float hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }

bool finite_all(const double* v, int n) noexcept {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

float sign_of(Side stance) noexcept { return stance == Side::kLeft ? -1.0f : 1.0f; }

// Result of combining the fits at one t.
struct Combined {
  float total, x, y, vs, vr, vx, vy, vz;
};

Combined combine(const Parabola& ps, const Parabola& px, const Parabola& pr, const Parabola& py, float vz,
                 float xlo, float xhi, float ylo, float yhi) noexcept {
  Combined c{};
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

// --- Software prefetch of the table regions a search reads.
//
// Why: a phase's tables go cold while the other phase runs (and, on a shared
// machine, while the thread sleeps), and the search reads them as a few hundred
// short rows whose addresses it knows up front. Issued together at the start,
// the misses overlap instead of stalling one by one (stride-jitter: lift-off and
// touchdown cycles ran at 3-4x the median). A hint only: results are unchanged.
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

// --- kTableScan helpers: field 0 of a table along one axis, for a fixed state.

// Rank-4 stance table along its last axis (all n nodes), bilinear in axes 0, 1
// (fractions f0, f1; d at the lower corner of axes 0..2) and linear in axis 2 (t).
// Written for the vectoriser (see CMakeLists.txt): no aliasing, no branches inside.
template <typename T>
void stance_row(const T* __restrict d, std::size_t s0, std::size_t s1, std::size_t s2, int n, float f0, float f1,
                float ft, float scale, float offset, float* __restrict out) noexcept {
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
             k10 * static_cast<float>(c[j]) + k11 * static_cast<float>(e[j]) + h00 * static_cast<float>(a[j + s2]) +
             h01 * static_cast<float>(b[j + s2]) + h10 * static_cast<float>(c[j + s2]) +
             h11 * static_cast<float>(e[j + s2]);
}

void stance_row(const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, const AxisPos& pt, float* out) noexcept {
  const tables::FieldDesc& fd = g.view().fields[0];
  const std::size_t base = p0.i * g.stride(0) + p1.i * g.stride(1) + pt.i * g.stride(2);
  const int n = static_cast<int>(g.n(3));
  if (fd.quant == tables::Quant::kFloat32)
    stance_row(static_cast<const float*>(g.view().field_data[0]) + base, g.stride(0), g.stride(1), g.stride(2), n,
               p0.f, p1.f, pt.f, 1.0f, 0.0f, out);
  else
    stance_row(static_cast<const std::int16_t*>(g.view().field_data[0]) + base, g.stride(0), g.stride(1), g.stride(2),
               n, p0.f, p1.f, pt.f, fd.scale, fd.offset, out);
}

// Rank-3 swing table {e, v, t} at e nodes e0 .. e0 + ne - 1, linear in v and t.
template <typename T>
void swing_row(const T* __restrict d, std::size_t s0, std::size_t s1, std::size_t s2, int ne, float fv, float ft,
               float scale, float offset, float* __restrict out) noexcept {
  if (ft == 0.0f) {  // at a t node (every table-region sample but swing_terminal_s): two reads per node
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

void swing_row(const GridTable<3>& g, int e0, int ne, const AxisPos& pv, const AxisPos& pt, float* out) noexcept {
  const tables::FieldDesc& fd = g.view().fields[0];
  const std::size_t base = static_cast<std::size_t>(e0) * g.stride(0) + pv.i * g.stride(1) + pt.i * g.stride(2);
  if (fd.quant == tables::Quant::kFloat32)
    swing_row(static_cast<const float*>(g.view().field_data[0]) + base, g.stride(0), g.stride(1), g.stride(2), ne, pv.f,
              pt.f, 1.0f, 0.0f, out);
  else
    swing_row(static_cast<const std::int16_t*>(g.view().field_data[0]) + base, g.stride(0), g.stride(1), g.stride(2), ne,
              pv.f, pt.f, fd.scale, fd.offset, out);
}

// Breakpoints of u -> V_stance(u) + V_swing(p - u) for one cycle: the decision
// nodes u_j (positions p - u_j on the swing e axis) and the swing e nodes whose
// u = p - e lies strictly inside the decision range (positions on the u axis).
void setup_axis(const GridTable<4>& st, const GridTable<3>& sw, float p, CoordinatorWorkspace::ScanAxis& a) noexcept {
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

// Exact minimum over u of the piecewise-linear stance[] (on the u nodes) plus the
// piecewise-linear swing[] (on the e nodes): every breakpoint. *u_out = argmin,
// parts in *vs, *vw. Branch-free loops (the argmin by selects), parts recomputed once.
float min_table(const CoordinatorWorkspace::ScanAxis& a, const float* __restrict st, float u_min, float u_step,
                float p, float e_min, float e_step, float* u_out, float* vs, float* vw) noexcept {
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
    *u_out = p - (e_min + e_step * static_cast<float>(a.e0 + a.bi[bb]));
    return bestb;
  }
  const int i = a.ie[bj];
  *vs = st[bj];
  *vw = sw[i] + a.fe[bj] * (sw[i + 1] - sw[i]);
  *u_out = u_min + u_step * static_cast<float>(bj);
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

}  // namespace

Status Coordinator::build(const PolicyTables& t, const CoordinatorConfig& cfg, Coordinator* out) noexcept {
  if (out == nullptr) return Status::kInvalidArgument;
  if (t.num_sagittal < 1 || t.num_sagittal > kMaxSagittalTables) return Status::kInvalidArgument;
  if (!(cfg.mass_kg > 0) || !(cfg.lipm_height_m > 0) || !(cfg.omega_sq_1ps2 > 0) || !(cfg.swing_terminal_s >= 0) ||
      !(cfg.swing_min_horizon_s > 0) || cfg.refine_subdivisions < 0 || cfg.polish_iterations < 0)
    return Status::kInvalidArgument;
  Coordinator c;
  c.cfg_ = cfg;
  c.num_sagittal_ = t.num_sagittal;
  Status st = Status::kOk;
  auto chk = [&st](Status s) {
    if (st == Status::kOk && s != Status::kOk) st = s;
  };
  for (int i = 0; i < t.num_sagittal; ++i) {
    chk(GridTable<4>::make(t.sagittal[i].single, 2, &c.sag_[i].single));
    chk(GridTable<3>::make(t.sagittal[i].dbl, 2, &c.sag_[i].dbl));
    chk(GridTable<3>::make(t.sagittal[i].fit, 3, &c.sag_[i].fit));
  }
  chk(GridTable<4>::make(t.coronal_single, 2, &c.cor_single_));
  chk(GridTable<3>::make(t.coronal_double, 2, &c.cor_double_));
  chk(GridTable<3>::make(t.coronal_fit, 3, &c.cor_fit_));
  chk(GridTable<3>::make(t.swing_x, 2, &c.swing_[0]));
  chk(GridTable<3>::make(t.swing_y, 2, &c.swing_[1]));
  chk(GridTable<3>::make(t.swing_z, 2, &c.swing_[2]));
  chk(GridTable<2>::make(t.swing_x_fit, 3, &c.swing_fit_[0]));
  chk(GridTable<2>::make(t.swing_y_fit, 3, &c.swing_fit_[1]));
  if (st != Status::kOk) return st;

  // Single support: t_td samples over the (first) sagittal fit's t_td axis.
  const GridTable<3>& f0 = c.sag_[0].fit;
  c.td_lo_ = f0.axis_min(2);
  c.td_hi_ = f0.axis_max(2);
  int K = cfg.num_td_samples > 0 ? cfg.num_td_samples : static_cast<int>(f0.n(2));
  if (K < 3) K = 3;
  if (K > kMaxTdSamples) K = kMaxTdSamples;
  c.num_td_ = K;
  for (int k = 0; k < K; ++k)
    c.td_samples_[k] = c.td_lo_ + (c.td_hi_ - c.td_lo_) * static_cast<float>(k) / static_cast<float>(K - 1);
  // Double support: t_t samples over the first sagittal double table's t_t axis.
  const GridTable<3>& d0 = c.sag_[0].dbl;
  int Kd = cfg.num_dt_samples > 0 ? cfg.num_dt_samples : static_cast<int>(4 * (d0.n(2) - 1) + 1);
  if (Kd < 3) Kd = 3;
  if (Kd > kMaxTdSamples) Kd = kMaxTdSamples;
  c.num_dt_ = Kd;
  for (int k = 0; k < Kd; ++k)
    c.dt_samples_[k] = d0.axis_min(2) + (d0.axis_max(2) - d0.axis_min(2)) * static_cast<float>(k) /
                                            static_cast<float>(Kd - 1);
  for (int i = 0; i < c.num_sagittal_; ++i) {
    for (int k = 0; k < K; ++k) c.sag_[i].fit_t[k] = c.sag_[i].fit.axis_pos(2, c.td_samples_[k]);
    for (int k = 0; k < Kd; ++k) c.sag_[i].dbl_t[k] = c.sag_[i].dbl.axis_pos(2, c.dt_samples_[k]);
  }
  for (int k = 0; k < K; ++k) {
    c.cor_fit_t_[k] = c.cor_fit_.axis_pos(2, c.td_samples_[k]);
    c.swing_fit_t_[0][k] = c.swing_fit_[0].axis_pos(1, c.td_samples_[k]);
    c.swing_fit_t_[1][k] = c.swing_fit_[1].axis_pos(1, c.td_samples_[k]);
    c.swing_z_t_[k] = c.swing_[2].axis_pos(2, c.td_samples_[k]);
  }
  for (int k = 0; k < Kd; ++k) c.cor_dbl_t_[k] = c.cor_double_.axis_pos(2, c.dt_samples_[k]);

  // kTableScan: the t_td nodes of every single-support table (union), the
  // terminal samples and swing_terminal_s; sorted, duplicates removed.
  if (cfg.search == CoordinatorConfig::Search::kTableScan) {
    if (c.cor_single_.n(3) > static_cast<std::uint32_t>(kMaxScanNodes) ||
        c.swing_[0].n(0) > static_cast<std::uint32_t>(kMaxScanNodes) ||
        c.swing_[1].n(0) > static_cast<std::uint32_t>(kMaxScanNodes) ||
        c.swing_[2].n(2) > static_cast<std::uint32_t>(kMaxTdSamples))
      return Status::kInvalidArgument;
    for (int i = 0; i < c.num_sagittal_; ++i)
      if (c.sag_[i].single.n(3) > static_cast<std::uint32_t>(kMaxScanNodes)) return Status::kInvalidArgument;
    float cand[4 * kMaxTdSamples];
    int nc = 0;
    auto push = [&](float tv) {
      if (!(tv >= c.td_lo_ - 1e-6f && tv <= c.td_hi_ + 1e-6f) || nc >= 4 * kMaxTdSamples) return;
      cand[nc++] = tv;
    };
    auto push_axis = [&](const auto& g, int axis) {
      for (std::uint32_t i = 0; i < g.n(axis); ++i) push(g.axis_value(axis, i));
    };
    for (int i = 0; i < c.num_sagittal_; ++i) push_axis(c.sag_[i].single, 2);
    push_axis(c.cor_single_, 2);
    for (int a = 0; a < 3; ++a) push_axis(c.swing_[a], 2);
    const float tsw = static_cast<float>(cfg.swing_terminal_s);
    if (tsw > 0.0f) {
      push(tsw);
      const float h = static_cast<float>(cfg.scan_terminal_step_s);
      if (h > 0.0f)
        for (int j = 1; static_cast<float>(j) * h < tsw - 1e-6f && j < kMaxTdSamples; ++j) push(static_cast<float>(j) * h);
    }
    for (int i = 1; i < nc; ++i)  // insertion sort (build time)
      for (int j = i; j > 0 && cand[j - 1] > cand[j]; --j) {
        const float tmp = cand[j];
        cand[j] = cand[j - 1];
        cand[j - 1] = tmp;
      }
    int ns = 0;
    for (int i = 0; i < nc; ++i) {
      if (ns > 0 && cand[i] - c.scan_samples_[ns - 1] < 1e-5f) continue;
      if (ns >= kMaxTdSamples) return Status::kInvalidArgument;
      c.scan_samples_[ns++] = cand[i];
    }
    if (ns < 1) return Status::kInvalidArgument;
    c.num_scan_ = ns;
    for (int k = 0; k < ns; ++k) {
      const float tk = c.scan_samples_[k];
      for (int i = 0; i < c.num_sagittal_; ++i) c.sag_[i].scan_t[k] = c.sag_[i].single.axis_pos(2, tk);
      c.scan_cor_t_[k] = c.cor_single_.axis_pos(2, tk);
      for (int a = 0; a < 3; ++a) c.scan_swing_t_[a][k] = c.swing_[a].axis_pos(2, tk);
    }
  }
  c.ready_ = true;
  *out = c;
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

// Minimum-effort cubic from (e, v0) to (0, vf) in time T (e = p - target):
// (with a free touchdown velocity: the quadratic a0 (1 - t/T), see below)
//   a(t) = a0 + j t,  a0 = 6 D / T^2 - 2 E / T,  D = -e - v0 T,  E = vf - v0,
//   cost W int a^2 = W (12 D^2 / T^3 - 12 D E / T^2 + 4 E^2 / T)
//                  = W (E^2 / T + 12 / T^3 (e - e*)^2),  e* = -(v0 + vf) T / 2.
Parabola Coordinator::terminal_parabola(int axis, float v0, float T) const noexcept {
  const float Th = T > static_cast<float>(cfg_.swing_min_horizon_s) ? T : static_cast<float>(cfg_.swing_min_horizon_s);
  const float vf = static_cast<float>(cfg_.swing_touchdown_velocity_mps[axis]);
  const float W = static_cast<float>(cfg_.swing_effort_weight[axis]);
  if (cfg_.swing_free_touchdown_velocity[axis]) {
    // a(t) = a0 (1 - t/T), a0 = 3 D / T^2: cost W 3 D^2 / T^3, D = -(e + v0 T).
    return Parabola{0.0f, -v0 * Th, 3.0f * W / (Th * Th * Th)};
  }
  const float E = vf - v0;
  return Parabola{W * E * E / Th, -0.5f * (v0 + vf) * Th, 12.0f * W / (Th * Th * Th)};
}

float Coordinator::terminal_accel(int axis, float e, float v0, float T) const noexcept {
  const float Th = T > static_cast<float>(cfg_.swing_min_horizon_s) ? T : static_cast<float>(cfg_.swing_min_horizon_s);
  const float vf = static_cast<float>(cfg_.swing_touchdown_velocity_mps[axis]);
  const float D = -e - v0 * Th;
  if (cfg_.swing_free_touchdown_velocity[axis]) return 3.0f * D / (Th * Th);
  const float E = vf - v0;
  return 6.0f * D / (Th * Th) - 2.0f * E / Th;
}

float Coordinator::cap(float v) const noexcept {
  const float c = static_cast<float>(cfg_.swing_terminal_value_cap);
  return (c > 0.0f && v > c) ? c : v;
}

Coordinator::Tails Coordinator::tails(const MirroredState& m, bool* oor) const noexcept {
  Tails tl{};
  const float tsw = static_cast<float>(cfg_.swing_terminal_s);
  if (!(tsw > 0.0f)) return tl;
  const float v[3] = {m.vpx, m.vpy, m.vpz};
  for (int a = 0; a < 3; ++a) {
    const Parabola p = terminal_parabola(a, v[a], tsw);
    // x, y: the table at the analytic vertex; z: the table at the current state.
    const float e = a < 2 ? p.u0 : m.pz;
    const float x[3] = {e, v[a], tsw};
    const float vt = swing_[a].lookup(0, x, oor);
    tl.v[a] = vt - p.eval(e);
  }
  return tl;
}

float Coordinator::swing_value(int axis, float e, float v, float t, const Tails& tl, bool* oor) const noexcept {
  if (t < static_cast<float>(cfg_.swing_terminal_s)) return cap(tl.v[axis] + terminal_parabola(axis, v, t).eval(e));
  const float x[3] = {e, v, t};
  return swing_[axis].lookup(0, x, oor);
}

SubsystemValues Coordinator::full_values(int si, const MirroredState& m, float t, float x, float y,
                                         std::uint8_t* oor) const noexcept {
  SubsystemValues v;
  bool o[5] = {false, false, false, false, false};
  const Tails tl = tails(m, &o[2]);
  const float xs[4] = {m.cx, m.vx, t, x};
  v.sagittal = sag_[si].single.lookup(0, xs, &o[0]);
  const float xr[4] = {m.cy, m.vy, t, y};
  v.coronal = cor_single_.lookup(0, xr, &o[1]);
  v.swing_x = swing_value(0, m.px - x, m.vpx, t, tl, &o[2]);
  v.swing_y = swing_value(1, m.py - y, m.vpy, t, tl, &o[3]);
  v.swing_z = swing_value(2, m.pz, m.vpz, t, tl, &o[4]);
  if (oor != nullptr) {
    *oor = 0;
    for (int i = 0; i < 5; ++i)
      if (o[i]) *oor |= static_cast<std::uint8_t>(1u << i);
  }
  return v;
}

Status Coordinator::step(const CoordinatorInputs& in, CoordinatorWorkspace& ws, CoordinatorOutputs& out) const noexcept {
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
  if (finite_in) st = in.phase == Phase::kSingleSupport ? step_single(in, ws, out) : step_double(in, ws, out);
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

void Coordinator::fits_single(const MirroredState& m, const Sag& S, const Tails& tl, float s, CoordinatorWorkspace& ws,
                              CoordinatorOutputs& out, bool* oor, float* t_best_p, float* x_best_p,
                              float* y_best_p) const noexcept {
  const float tsw = static_cast<float>(cfg_.swing_terminal_s);
  const float xlo = S.single.axis_min(3), xhi = S.single.axis_max(3);
  const float ylo = cor_single_.axis_min(3), yhi = cor_single_.axis_max(3);
  bool* o = oor;

  // Stencils over the state axes, shared by every t_td sample.
  const float ks[2] = {m.cx, m.vx};
  const Stencil<3> ss = S.fit.locate_leading(ks);
  const float kr[2] = {m.cy, m.vy};
  const Stencil<3> sr = cor_fit_.locate_leading(kr);
  const Stencil<2> sx = swing_fit_[0].locate_leading(&m.vpx);
  const Stencil<2> sy = swing_fit_[1].locate_leading(&m.vpy);
  const float kz[2] = {m.pz, m.vpz};
  const Stencil<3> sz = swing_[2].locate_leading(kz);
  o[0] |= ss.out_of_range;
  o[1] |= sr.out_of_range;
  o[2] |= sx.out_of_range;
  o[3] |= sy.out_of_range;
  o[4] |= sz.out_of_range;

  // Swing parabolas in x_td (y_td): x_td = p - e, so the vertex is p - e0.
  auto swing_fit = [&](int axis, float t, int k, const Stencil<2>& st, float p, float v) -> Parabola {
    Parabola q;
    if (t < tsw) {
      q = terminal_parabola(axis, v, t);
      q.v0 += tl.v[axis];
    } else {
      q = fit_at(swing_fit_[axis], st, swing_fit_t_[axis][k]);
    }
    return Parabola{q.v0, p - q.u0, q.a};
  };
  auto z_value = [&](float t, int k) -> float {
    if (t < tsw) return cap(tl.v[2] + terminal_parabola(2, m.vpz, t).eval(m.pz));
    return swing_[2].sample_sweep(0, sz.base, sz.frac, swing_z_t_[k]);
  };

  // Coarse 1-D search over the t_td samples.
  const int K = num_td_;
  int kbest = 0;
  float best = INFINITY;
  for (int k = 0; k < K; ++k) {
    const float t = td_samples_[k];
    ws.fit_s[k] = fit_at(S.fit, ss, S.fit_t[k]);
    ws.fit_r[k] = fit_at(cor_fit_, sr, cor_fit_t_[k]);
    ws.fit_x[k] = swing_fit(0, t, k, sx, m.px, m.vpx);
    ws.fit_y[k] = swing_fit(1, t, k, sy, m.py, m.vpy);
    ws.vz[k] = z_value(t, k);
    const Combined c = combine(ws.fit_s[k], ws.fit_x[k], ws.fit_r[k], ws.fit_y[k], ws.vz[k], xlo, xhi, ylo, yhi);
    out.t_s[k] = t;
    out.total_value[k] = c.total;
    out.v_sagittal[k] = c.vs;
    out.v_coronal[k] = c.vr;
    out.v_swing_x[k] = c.vx;
    out.v_swing_y[k] = c.vy;
    out.v_swing_z[k] = c.vz;
    out.x_td_star_m[k] = c.x;
    out.y_td_star_m[k] = s * c.y;
    if (c.total < best) {
      best = c.total;
      kbest = k;
    }
  }
  out.num_samples = K;

  // Pattern search for x_td and y_td on the full tables at time t (x enters only
  // V_s + V_x, y only V_r + V_y). Returns V_s + V_x + V_r + V_y at the result.
  auto polish = [&](float t, float& x, float& y, int iters) -> float {
    auto fx = [&](float xv) {
      const float xs[4] = {m.cx, m.vx, t, xv};
      return S.single.lookup(0, xs) + swing_value(0, m.px - xv, m.vpx, t, tl, nullptr);
    };
    auto fy = [&](float yv) {
      const float xr[4] = {m.cy, m.vy, t, yv};
      return cor_single_.lookup(0, xr) + swing_value(1, m.py - yv, m.vpy, t, tl, nullptr);
    };
    const float h0 = static_cast<float>(cfg_.polish_initial_step);
    float hx = h0 * S.single.axis_step(3), hy = h0 * cor_single_.axis_step(3);
    float bx = fx(x), by = fy(y);
    for (int it = 0; it < iters; ++it) {
      const float xp = clampf(x + hx, xlo, xhi), xm = clampf(x - hx, xlo, xhi);
      const float vxp = fx(xp), vxm = fx(xm);
      if (vxp < bx && vxp <= vxm) {
        bx = vxp;
        x = xp;
      } else if (vxm < bx) {
        bx = vxm;
        x = xm;
      } else {
        hx *= 0.5f;
      }
      const float yp = clampf(y + hy, ylo, yhi), ym = clampf(y - hy, ylo, yhi);
      const float vyp = fy(yp), vym = fy(ym);
      if (vyp < by && vyp <= vym) {
        by = vyp;
        y = yp;
      } else if (vym < by) {
        by = vym;
        y = ym;
      } else {
        hy *= 0.5f;
      }
    }
    return bx + by;
  };

  // Re-rank the best local minima of the fitted sum on the full tables: the
  // fits model each value by its curvature at the minimum, which misjudges the
  // trade-off between the strongly asymmetric stance values and the swing values.
  if (cfg_.num_candidates > 1 && cfg_.polish_iterations > 0) {
    constexpr int kMaxCand = 8;
    int cand[kMaxCand];
    int nc = 0;
    const int want = cfg_.num_candidates < kMaxCand ? cfg_.num_candidates : kMaxCand;
    for (int k = 0; k < K; ++k) {
      const bool lmin = (k == 0 || out.total_value[k] <= out.total_value[k - 1]) &&
                        (k == K - 1 || out.total_value[k] <= out.total_value[k + 1]);
      if (!lmin) continue;
      // Insert into the sorted list of the `want` lowest.
      int pos = nc;
      while (pos > 0 && out.total_value[cand[pos - 1]] > out.total_value[k]) --pos;
      if (pos >= want) continue;
      const int last = nc < want ? nc : want - 1;
      for (int j = last; j > pos; --j) cand[j] = cand[j - 1];
      cand[pos] = k;
      if (nc < want) ++nc;
    }
    float best_true = INFINITY;
    // A sparse scan of the full tables at the fits' x_td*(t), y_td*(t).
    if (cfg_.true_scan_stride > 0) {
      for (int k = 0; k < K; k += cfg_.true_scan_stride) {
        const float t = td_samples_[k];
        const float x = out.x_td_star_m[k], y = out.y_td_star_m[k] * s;
        const float xs4[4] = {m.cx, m.vx, t, x};
        const float xr4[4] = {m.cy, m.vy, t, y};
        const float v = S.single.lookup(0, xs4) + cor_single_.lookup(0, xr4) +
                        swing_value(0, m.px - x, m.vpx, t, tl, nullptr) + swing_value(1, m.py - y, m.vpy, t, tl, nullptr) +
                        ws.vz[k];
        if (v < best_true) {
          best_true = v;
          kbest = k;
        }
      }
    }
    for (int j = 0; j < nc; ++j) {
      const int k = cand[j];
      float x = out.x_td_star_m[k], y = out.y_td_star_m[k] * s;
      const float v = polish(td_samples_[k], x, y, cfg_.candidate_polish_iterations) + ws.vz[k];
      if (v < best_true) {
        best_true = v;
        kbest = k;
      }
    }
    best = out.total_value[kbest];
  }

  // Refinement: sub-samples between the neighbours of the coarse minimum; the
  // table fits are linear in t between samples, the terminal parabolas exact.
  float t_best = td_samples_[kbest];
  float x_best = out.x_td_star_m[kbest];
  float y_best = out.y_td_star_m[kbest] * s;
  float& t_best_out = *t_best_p;
  float& x_best_out = *x_best_p;
  float& y_best_out = *y_best_p;
  // Fits (and terminal parabolas) at any t, interpolated between samples k0, k0+1.
  auto combined_at = [&](float t, int k0, float f) -> Combined {
    Parabola px, py;
    float vz;
    if (t < tsw) {
      px = terminal_parabola(0, m.vpx, t);
      px = Parabola{px.v0 + tl.v[0], m.px - px.u0, px.a};
      py = terminal_parabola(1, m.vpy, t);
      py = Parabola{py.v0 + tl.v[1], m.py - py.u0, py.a};
      vz = cap(tl.v[2] + terminal_parabola(2, m.vpz, t).eval(m.pz));
    } else {
      px = lerp(ws.fit_x[k0], ws.fit_x[k0 + 1], f);
      py = lerp(ws.fit_y[k0], ws.fit_y[k0 + 1], f);
      vz = ws.vz[k0] + f * (ws.vz[k0 + 1] - ws.vz[k0]);
    }
    return combine(lerp(ws.fit_s[k0], ws.fit_s[k0 + 1], f), px, lerp(ws.fit_r[k0], ws.fit_r[k0 + 1], f), py, vz,
                   xlo, xhi, ylo, yhi);
  };
  const int M = cfg_.refine_subdivisions;
  if (cfg_.refine == CoordinatorConfig::Refine::kParabolic) {
    if (kbest > 0 && kbest + 1 < K) {
      const float fm = out.total_value[kbest - 1], f0 = out.total_value[kbest], fp = out.total_value[kbest + 1];
      const float d2 = fm - 2.0f * f0 + fp;
      if (d2 > 0.0f) {
        float delta = 0.5f * (fm - fp) / d2;  // in samples, |delta| <= 1/2 at a sample minimum
        if (delta < -0.5f) delta = -0.5f;
        if (delta > 0.5f) delta = 0.5f;
        const int k0 = delta < 0.0f ? kbest - 1 : kbest;
        const float f = delta < 0.0f ? 1.0f + delta : delta;
        const float t = td_samples_[k0] + f * (td_samples_[k0 + 1] - td_samples_[k0]);
        const Combined c = combined_at(t, k0, f);
        // Keep the refinement only where the minimum is a flat bottom: next to a
        // kink (fall plateaus, the terminal region) the vertex of the parabola
        // lands on the steep side.
        if (c.total <= best + static_cast<float>(cfg_.refine_accept)) {
          t_best = t;
          x_best = c.x;
          y_best = c.y;
          best = c.total;
        }
      }
    }
  } else if (M > 0) {
    for (int side = -1; side <= 1; side += 2) {
      const int k0 = side < 0 ? kbest - 1 : kbest;
      if (k0 < 0 || k0 + 1 >= K) continue;
      for (int j = 1; j < M; ++j) {
        const float f = static_cast<float>(j) / static_cast<float>(M);
        const float t = td_samples_[k0] + f * (td_samples_[k0 + 1] - td_samples_[k0]);
        const Combined c = combined_at(t, k0, f);
        if (c.total < best) {
          best = c.total;
          t_best = t;
          x_best = c.x;
          y_best = c.y;
        }
      }
    }
  }

  // Scan the x_td and y_td grid nodes of the full tables at t_best (global in
  // x and y; the fits' vertex can be far from the tables' minimum), then polish.
  if (cfg_.node_scan) {
    auto scan = [&](auto&& f, const GridTable<4>& g, float lo, float hi, float& u) {
      float bv = f(u);
      for (std::uint32_t i = 0; i < g.n(3); ++i) {
        const float ui = clampf(g.axis_value(3, i), lo, hi);
        const float v = f(ui);
        if (v < bv) {
          bv = v;
          u = ui;
        }
      }
    };
    scan([&](float xv) {
           const float xs[4] = {m.cx, m.vx, t_best, xv};
           return S.single.lookup(0, xs) + swing_value(0, m.px - xv, m.vpx, t_best, tl, nullptr);
         },
         S.single, xlo, xhi, x_best);
    scan([&](float yv) {
           const float xr[4] = {m.cy, m.vy, t_best, yv};
           return cor_single_.lookup(0, xr) + swing_value(1, m.py - yv, m.vpy, t_best, tl, nullptr);
         },
         cor_single_, ylo, yhi, y_best);
  }
  if (cfg_.polish_iterations > 0) (void)polish(t_best, x_best, y_best, cfg_.polish_iterations);
  t_best_out = t_best;
  x_best_out = x_best;
  y_best_out = y_best;
}

void Coordinator::scan_single(const MirroredState& m, const Sag& S, const Tails& tl, float s, CoordinatorWorkspace& ws,
                              CoordinatorOutputs& out, float* t_best, float* x_best, float* y_best,
                              float reach) const noexcept {
  const float tsw = static_cast<float>(cfg_.swing_terminal_s);
  const float capv = static_cast<float>(cfg_.swing_terminal_value_cap);
  CoordinatorWorkspace::ScanAxis& ax = ws.scan[0];
  CoordinatorWorkspace::ScanAxis& ay = ws.scan[1];
  // Per cycle: state positions and the breakpoints (they depend on p only).
  const AxisPos sc = S.single.axis_pos(0, m.cx), sv = S.single.axis_pos(1, m.vx);
  const AxisPos rc = cor_single_.axis_pos(0, m.cy), rv = cor_single_.axis_pos(1, m.vy);
  const AxisPos xv = swing_[0].axis_pos(1, m.vpx), yv = swing_[1].axis_pos(1, m.vpy);
  // V_z at every t node of its table (bilinear in p_z, pdot_z; t is the last axis).
  float zrow[kMaxTdSamples];
  {
    const GridTable<3>& z = swing_[2];
    const AxisPos zp = z.axis_pos(0, m.pz), zv = z.axis_pos(1, m.vpz);
    const tables::FieldDesc& fd = z.view().fields[0];
    const std::size_t base = zp.i * z.stride(0) + zv.i * z.stride(1);
    const int n = static_cast<int>(z.n(2));
    if (fd.quant == tables::Quant::kFloat32)
      stance_row(static_cast<const float*>(z.view().field_data[0]) + base, z.stride(0), z.stride(1), 0, n, zp.f, zv.f,
                 0.0f, 1.0f, 0.0f, zrow);
    else
      stance_row(static_cast<const std::int16_t*>(z.view().field_data[0]) + base, z.stride(0), z.stride(1), 0, n, zp.f,
                 zv.f, 0.0f, fd.scale, fd.offset, zrow);
  }
  setup_axis(S.single, swing_[0], m.px, ax);
  setup_axis(cor_single_, swing_[1], m.py, ay);
  // Everything the scan below reads of field 0: the stance tables' (c, cdot)
  // corners over all t_td and x_td, the swing tables' e rows over all t_td.
  if (cfg_.prefetch) {
    prefetch_corners(S.single, sc.i, sv.i, S.single.n(2) * S.single.n(3));
    prefetch_corners(cor_single_, rc.i, rv.i, cor_single_.n(2) * cor_single_.n(3));
    for (int k = 0; k < 2; ++k) {
      const CoordinatorWorkspace::ScanAxis& a = k == 0 ? ax : ay;
      const GridTable<3>& g = swing_[k];
      const AxisPos& pv = k == 0 ? xv : yv;
      const std::size_t e = elem_bytes(g.view().fields[0]);
      const char* d = static_cast<const char*>(g.view().field_data[0]);
      for (int i = 0; i < a.ne; ++i)
        prefetch_bytes(d + e * (static_cast<std::size_t>(a.e0 + i) * g.stride(0) + pv.i * g.stride(1)),
                       e * (g.stride(1) + g.n(2)));  // both v corners: rows pv.i and pv.i + 1 are adjacent
    }
  }
  const float xmin = S.single.axis_min(3), xstep = S.single.axis_step(3);
  const float ymin = cor_single_.axis_min(3), ystep = cor_single_.axis_step(3);
  const float exmin = swing_[0].axis_min(0), exstep = swing_[0].axis_step(0);
  const float eymin = swing_[1].axis_min(0), eystep = swing_[1].axis_step(0);
  const float penalty = static_cast<float>(cfg_.reach_penalty);
  const float w2f = static_cast<float>(cfg_.omega_sq_1ps2);

  // The exact minimum over x_td and y_td at one t (positions on each table's t axis).
  struct At {
    float total, x, y, vs, vr, vx, vy, vz;
  };
  // Stance rows (all decision nodes) at a t position: node rows are computed
  // once per cycle each (two cached), rows between nodes (the terminal samples,
  // swing_terminal_s, the refinement) are interpolated from them.
  ax.node_idx = {-1, -1};
  ay.node_idx = {-1, -1};
  auto node_row = [](const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, int i, int keep,
                     CoordinatorWorkspace::ScanAxis& a) -> const float* {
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
  };
  auto row_at = [&](const GridTable<4>& g, const AxisPos& p0, const AxisPos& p1, const AxisPos& pt,
                    CoordinatorWorkspace::ScanAxis& a) -> const float* {
    const int i = static_cast<int>(pt.i);
    const float* r0 = node_row(g, p0, p1, i, -2, a);
    if (pt.f == 0.0f) return r0;
    const float* r1 = node_row(g, p0, p1, i + 1, i, a);
    float* o = a.stance.data();
    const int n = static_cast<int>(g.n(3));
    for (int j = 0; j < n; ++j) o[j] = r0[j] + pt.f * (r1[j] - r0[j]);
    return o;
  };
  auto at = [&](float t, const AxisPos& ps, const AxisPos& pr, const AxisPos& px, const AxisPos& py,
                const AxisPos& pz) -> At {
    At r{};
    const float* stx = row_at(S.single, sc, sv, ps, ax);
    const float* sty = row_at(cor_single_, rc, rv, pr, ay);
    if (reach > 0.0f) {  // x_td beyond the leg's reach from the CoM at t: penalised
      const float xr = m.cx + m.vx * t + 0.5f * w2f * m.cx * t * t + reach;
      float* b = ax.bounded.data();
      for (int j = 0; j < ax.n_u; ++j)
        b[j] = stx[j] + ((xmin + xstep * static_cast<float>(j)) > xr ? penalty : 0.0f);
      stx = b;
    }
    if (t < tsw) {
      const Parabola qx = terminal_parabola(0, m.vpx, t), qy = terminal_parabola(1, m.vpy, t);
      // In u = x_td: e = p - u, so q(u) = v0 + a (u - (p - e0))^2.
      const float bx = min_terminal(ax.n_u, stx, xmin, xstep, tl.v[0] + qx.v0, qx.a, m.px - qx.u0, capv, &r.x, &r.vs,
                                    &r.vx);
      const float by = min_terminal(ay.n_u, sty, ymin, ystep, tl.v[1] + qy.v0, qy.a, m.py - qy.u0, capv, &r.y, &r.vr,
                                    &r.vy);
      r.vz = cap(tl.v[2] + terminal_parabola(2, m.vpz, t).eval(m.pz));
      r.total = bx + by + r.vz;
    } else {
      swing_row(swing_[0], ax.e0, ax.ne, xv, px, ax.swing.data());
      swing_row(swing_[1], ay.e0, ay.ne, yv, py, ay.swing.data());
      const float bx = min_table(ax, stx, xmin, xstep, m.px, exmin, exstep, &r.x, &r.vs, &r.vx);
      const float by = min_table(ay, sty, ymin, ystep, m.py, eymin, eystep, &r.y, &r.vr, &r.vy);
      r.vz = zrow[pz.i] + pz.f * (zrow[pz.i + 1] - zrow[pz.i]);
      r.total = bx + by + r.vz;
    }
    return r;
  };

  const int N = num_scan_;
  int kb = 0;
  float best = INFINITY;
  for (int k = 0; k < N; ++k) {
    const float t = scan_samples_[k];
    const At r = at(t, S.scan_t[k], scan_cor_t_[k], scan_swing_t_[0][k], scan_swing_t_[1][k], scan_swing_t_[2][k]);
    out.t_s[k] = t;
    out.total_value[k] = r.total;
    out.v_sagittal[k] = r.vs;
    out.v_coronal[k] = r.vr;
    out.v_swing_x[k] = r.vx;
    out.v_swing_y[k] = r.vy;
    out.v_swing_z[k] = r.vz;
    out.x_td_star_m[k] = r.x;
    out.y_td_star_m[k] = s * r.y;
    if (r.total < best) {
      best = r.total;
      kb = k;
    }
  }
  out.num_samples = N;
  float tb = scan_samples_[kb], xb = out.x_td_star_m[kb], yb = s * out.y_td_star_m[kb];
  // Refinement: the vertex of the parabola through the best sample and its
  // neighbours, evaluated exactly; kept if within refine_accept of the best.
  if (cfg_.scan_refine && kb > 0 && kb + 1 < N) {
    const float t0 = scan_samples_[kb - 1], t1 = tb, t2 = scan_samples_[kb + 1];
    const float g0 = out.total_value[kb - 1], g1 = best, g2 = out.total_value[kb + 1];
    const float a = (t1 - t0) * (g1 - g2), b = (t1 - t2) * (g1 - g0);
    const float den = a - b;
    if (den != 0.0f) {
      float tr = t1 - 0.5f * ((t1 - t0) * a - (t1 - t2) * b) / den;
      if (tr > t0 && tr < t2 && std::fabs(tr - t1) > 1e-4f) {
        const At r = at(tr, S.single.axis_pos(2, tr), cor_single_.axis_pos(2, tr), swing_[0].axis_pos(2, tr),
                        swing_[1].axis_pos(2, tr), swing_[2].axis_pos(2, tr));
        if (r.total <= best + static_cast<float>(cfg_.refine_accept)) {
          tb = tr;
          xb = r.x;
          yb = r.y;
        }
      }
    }
  }
  *t_best = tb;
  *x_best = xb;
  *y_best = yb;
}

Status Coordinator::step_single(const CoordinatorInputs& in, CoordinatorWorkspace& ws,
                                CoordinatorOutputs& out) const noexcept {
  const float s = sign_of(in.stance);
  const MirroredState m = mirror(in);
  const Sag& S = sag_[in.sagittal_index];
  const float tsw = static_cast<float>(cfg_.swing_terminal_s);
  bool o[5] = {false, false, false, false, false};
  const Tails tl = tails(m, &o[2]);
  float t_best = 0.0f, x_best = 0.0f, y_best = 0.0f;
  if (cfg_.search == CoordinatorConfig::Search::kFits) {
    fits_single(m, S, tl, s, ws, out, o, &t_best, &x_best, &y_best);
  } else {
    scan_single(m, S, tl, s, ws, out, &t_best, &x_best, &y_best, static_cast<float>(in.max_step_ahead_of_com_m));
    const float kz[2] = {m.pz, m.vpz};
    o[4] |= swing_[2].locate_leading(kz).out_of_range;
  }


  // Controls from each policy at the decision.
  const float xs[4] = {m.cx, m.vx, t_best, x_best};
  const Stencil<4> s4 = S.single.locate(xs);
  const float vs = S.single.sample(0, s4);
  const float tau_y = S.single.sample(1, s4);
  const float xr[4] = {m.cy, m.vy, t_best, y_best};
  const Stencil<4> r4 = cor_single_.locate(xr);
  const float vr = cor_single_.sample(0, r4);
  const float tau_x_m = cor_single_.sample(1, r4);
  o[0] |= s4.out_of_range;
  o[1] |= r4.out_of_range;

  const bool terminal = t_best < tsw;
  float acc[3], val[3];
  const float e[3] = {m.px - x_best, m.py - y_best, m.pz};
  const float v[3] = {m.vpx, m.vpy, m.vpz};
  for (int a = 0; a < 3; ++a) {
    if (terminal) {
      acc[a] = terminal_accel(a, e[a], v[a], t_best);
      val[a] = cap(tl.v[a] + terminal_parabola(a, v[a], t_best).eval(e[a]));
    } else {
      const float x3[3] = {e[a], v[a], t_best};
      const Stencil<3> s3 = swing_[a].locate(x3);
      o[2 + a] |= s3.out_of_range;
      val[a] = swing_[a].sample(0, s3);
      acc[a] = swing_[a].sample(1, s3);
    }
  }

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
  out.t_decision_s = t_best;
  out.x_td_m = x_best;
  out.y_td_m = s * y_best;
  out.transition_due = t_best <= static_cast<float>(cfg_.transition_threshold_s);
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
      out.pddot_swing_des_mps2[0] = terminal_accel(0, static_cast<float>(in.p_swing_m[0] - x_held),
                                                   static_cast<float>(in.pdot_swing_mps[0]), static_cast<float>(T));
      out.x_td_m = x_held;
      out.x_td_latched = true;
      out.latched_t_td_s = t_held;
    }
  }
  std::uint8_t mask = 0;
  for (int i = 0; i < 5; ++i)
    if (o[i]) mask |= static_cast<std::uint8_t>(1u << i);
  out.out_of_range = mask;
  return mask != 0 ? Status::kOutOfRange : Status::kOk;
}

Status Coordinator::step_double(const CoordinatorInputs& in, CoordinatorWorkspace& /*ws*/,
                                CoordinatorOutputs& out) const noexcept {
  const float s = sign_of(in.stance);
  const MirroredState m = mirror(in);
  const Sag& S = sag_[in.sagittal_index];
  const float ks[2] = {m.cx, m.vx};
  const Stencil<3> ss = S.dbl.locate_leading(ks);
  const float kr[2] = {m.cy, m.vy};
  const Stencil<3> sr = cor_double_.locate_leading(kr);

  const int K = num_dt_;
  // Latest lift-off allowed (see CoordinatorInputs::time_in_phase_s): the t_t
  // clock counts down from touchdown as the tables assume. A set whose double
  // support axis is shorter than the samples' (the fast sets: the trailing leg's
  // reach) caps the double support at its own axis.
  const float t_top = std::fmin(dt_samples_[K - 1], S.dbl.axis_max(2));
  float t_cap = t_top;
  if (in.time_in_phase_s >= 0.0) {
    t_cap = t_top - static_cast<float>(in.time_in_phase_s);
    if (t_cap < dt_samples_[0]) t_cap = dt_samples_[0];
  }
  int kbest = 0;
  float best = INFINITY;
  for (int k = 0; k < K; ++k) {
    const float vs = S.dbl.sample_sweep(0, ss.base, ss.frac, S.dbl_t[k]);
    const float vr = cor_double_.sample_sweep(0, sr.base, sr.frac, cor_dbl_t_[k]);
    out.t_s[k] = dt_samples_[k];
    out.v_sagittal[k] = vs;
    out.v_coronal[k] = vr;
    out.v_swing_x[k] = out.v_swing_y[k] = out.v_swing_z[k] = 0.0f;
    out.x_td_star_m[k] = out.y_td_star_m[k] = 0.0f;
    out.total_value[k] = vs + vr;
    if (dt_samples_[k] <= t_cap && vs + vr < best) {
      best = vs + vr;
      kbest = k;
    }
  }
  out.num_samples = K;
  float t_best = dt_samples_[kbest];
  // The cap between two samples: the cap itself is a candidate too.
  bool at_cap = false;
  if (t_cap < t_top && t_cap > dt_samples_[kbest]) {
    const float vs = S.dbl.sample_sweep(0, ss.base, ss.frac, S.dbl.axis_pos(2, t_cap));
    const float vr = cor_double_.sample_sweep(0, sr.base, sr.frac, cor_double_.axis_pos(2, t_cap));
    if (vs + vr < best) {
      best = vs + vr;
      t_best = t_cap;
      at_cap = true;
    }
  }
  const int M = cfg_.refine == CoordinatorConfig::Refine::kParabolic ? 0 : cfg_.refine_subdivisions;
  if (!at_cap && cfg_.refine == CoordinatorConfig::Refine::kParabolic && kbest > 0 && kbest + 1 < K) {
    const float fm = out.total_value[kbest - 1], f0 = out.total_value[kbest], fp = out.total_value[kbest + 1];
    const float d2 = fm - 2.0f * f0 + fp;
    if (d2 > 0.0f) {
      float delta = 0.5f * (fm - fp) / d2;
      if (delta < -0.5f) delta = -0.5f;
      if (delta > 0.5f) delta = 0.5f;
      t_best = dt_samples_[kbest] + delta * (dt_samples_[1] - dt_samples_[0]);
      if (t_best > t_cap) t_best = t_cap;
    }
  }
  for (int side = -1; side <= 1 && M > 0 && !at_cap; side += 2) {
    const int k0 = side < 0 ? kbest - 1 : kbest;
    if (k0 < 0 || k0 + 1 >= K) continue;
    for (int j = 1; j < M; ++j) {
      const float t = dt_samples_[k0] + static_cast<float>(j) / static_cast<float>(M) * (dt_samples_[k0 + 1] - dt_samples_[k0]);
      if (t > t_cap) break;
      const float vs = S.dbl.sample_sweep(0, ss.base, ss.frac, S.dbl.axis_pos(2, t));
      const float vr = cor_double_.sample_sweep(0, sr.base, sr.frac, cor_double_.axis_pos(2, t));
      if (vs + vr < best) {
        best = vs + vr;
        t_best = t;
      }
    }
  }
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
  std::uint8_t mask = 0;
  if (ss.out_of_range) mask |= kOorSagittal;
  if (sr.out_of_range) mask |= kOorCoronal;
  out.out_of_range = mask;
  return mask != 0 ? Status::kOutOfRange : Status::kOk;
}

}  // namespace stride::core::policy
