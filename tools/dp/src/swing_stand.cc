// Swing (finite horizon, one backward pass) and standing (infinite horizon,
// modified policy iteration / random-action VI) DPs, the parabolic fits, decimation.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "parallel.h"
#include "stride/dp/lq.h"
#include "stride/dp/solver.h"

namespace stride::dp {
namespace {

bool locate(const AxisSpec& a, double x, int* i, double* f) {
  const double u = (x - a.min) / a.step();
  if (u < -1e-9 || u > (a.n - 1) + 1e-9) return false;
  int i0 = std::clamp(static_cast<int>(std::floor(u)), 0, a.n - 2);
  *i = i0;
  *f = std::clamp(u - i0, 0.0, 1.0);
  return true;
}

// Bilinear value on a plane [i][j] (n0 x n1) or `fall` outside.
double plane_interp(const float* v, const AxisSpec& a0, const AxisSpec& a1, double x0, double x1,
                    double fall) {
  int i, j;
  double f, g;
  if (!locate(a0, x0, &i, &f) || !locate(a1, x1, &j, &g)) return fall;
  const int n1 = a1.n;
  const float* p = v + static_cast<std::size_t>(i) * n1 + j;
  return (1 - f) * ((1 - g) * p[0] + g * p[1]) + f * ((1 - g) * p[n1] + g * p[n1 + 1]);
}

// Minimise q(u) over n candidates on [-umax, umax] plus parabolic refinement.
template <class Q>
void minimise(const Q& q, int n, double umax, int refine, double* u_best, double* q_best, std::uint64_t* ev) {
  double qs[257] = {};
  int best = 0;
  const double h0 = 2.0 * umax / (n - 1);
  for (int k = 0; k < n; ++k) {
    qs[k] = q(-umax + h0 * k);
    if (qs[k] < qs[best]) best = k;
  }
  *ev += n;
  double ub = -umax + h0 * best, qb = qs[best];
  if (refine > 0 && best > 0 && best < n - 1) {
    double h = h0, ql = qs[best - 1], qr = qs[best + 1];
    for (int it = 0; it < refine; ++it) {
      if (it > 0) {
        h *= 0.5;
        ql = q(ub - h);
        qr = q(ub + h);
        *ev += 2;
      }
      const double den = ql - 2.0 * qb + qr;
      if (!(den > 1e-15)) break;
      const double uc = std::clamp(ub - 0.5 * h * (qr - ql) / den, ub - h, ub + h);
      const double qc = q(uc);
      ++*ev;
      if (qc < qb) {
        qb = qc;
        ub = uc;
      }
    }
  }
  *u_best = ub;
  *q_best = qb;
}

}  // namespace

OwnedTable solve_swing(const SwingSpec& s, const SolverOptions& opt, SolveReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  const double dt = s.num.dt_s;
  if (std::fabs(s.t_td_s.min) > 1e-12 || std::fabs(s.t_td_s.step() - dt) > 1e-9) {
    throw std::runtime_error("swing: t_td_s must start at 0 with step dt_s");
  }
  if (s.num.n_controls < 2 || s.num.n_controls > 257) throw std::runtime_error("swing: 2..257 controls");
  const int ne = s.e_m.n, nv = s.edot_mps.n, nt = s.t_td_s.n;
  const std::size_t plane = static_cast<std::size_t>(ne) * nv;
  const double gamma = s.model.discount(dt);
  const int n_analytic = static_cast<int>(std::floor(s.analytic_below_s / dt + 1e-9));
  std::vector<float> V(plane * nt), U(plane * nt), R(plane * nt, 0.0f);
  Pool pool(opt.threads);
  SolveReport rep;
  rep.method = Method::kFast;
  const double fall = s.num.fall_value;
  // Exact unbounded LQ value per layer as a quadratic form in (e, v):
  // q[0] e^2 + 2 q[1] e v + q[2] v^2 + 2 q[3] e + 2 q[4] v + q[5] (layer 0 uses k = 1).
  std::vector<std::array<double, 6>> Q(nt);
  for (int t = 0; t < nt; ++t) {
    const int k = std::max(t, 1);
    const double sc = 0.1;
    auto f = [&](double e, double v) {
      return lq::swing_cost_to_go(e, v, k, dt, gamma, s.w_acc, s.w_pos, s.pos_ref_m, s.w_touchdown_vel);
    };
    const double r = f(0, 0), ep = f(sc, 0), em = f(-sc, 0), vp = f(0, sc), vm = f(0, -sc), ev = f(sc, sc);
    auto& q = Q[t];
    q[0] = (ep + em - 2 * r) / (2 * sc * sc);
    q[2] = (vp + vm - 2 * r) / (2 * sc * sc);
    q[3] = (ep - em) / (4 * sc);
    q[4] = (vp - vm) / (4 * sc);
    q[5] = r;
    q[1] = (ev - r - q[0] * sc * sc - q[2] * sc * sc - 2 * q[3] * sc - 2 * q[4] * sc) / (2 * sc * sc);
  }
  auto vlq = [&](int t, double e, double v) {
    if (!s.residual_lq) return 0.0;
    const auto& q = Q[t];
    return q[0] * e * e + 2 * q[1] * e * v + q[2] * v * v + 2 * q[3] * e + 2 * q[4] * v + q[5];
  };
  const bool ground = s.axis == SwingSpec::Axis::kZ;
  for (int t = 0; t < nt; ++t) {
    float* v = &V[t * plane];
    float* u = &U[t * plane];
    float* res = &R[t * plane];
    const float* src = t > 0 ? &R[(t - 1) * plane] : nullptr;
    const bool analytic = t <= n_analytic;
    std::vector<std::uint64_t> ev(ne, 0);
    pool.run(
        ne,
        [&](long b, long e) {
          for (long ie = b; ie < e; ++ie) {
            const double x = s.e_m.at(static_cast<int>(ie));
            for (int iv = 0; iv < nv; ++iv) {
              const double xd = s.edot_mps.at(iv);
              double ub, qb;
              if (analytic) {
                // Exact discrete LQ to meet e = 0 at touchdown, with the touchdown-velocity
                // cost (t = 0 uses the one-step value).
                qb = lq::swing_cost_to_go(x, xd, std::max(t, 1), dt, gamma, s.w_acc, s.w_pos, s.pos_ref_m,
                                          s.w_touchdown_vel, &ub);
                qb = std::min(qb, fall);
              } else {
                const double c0 = dt * s.w_pos * (x - s.pos_ref_m) * (x - s.pos_ref_m);
                // Outside the grid the residual is held at its border value (the LQ part
                // extrapolates); only a swing-z foot below the ground is a fall.
                auto q = [&](double a) {
                  const double xn = x + xd * dt + 0.5 * a * dt * dt, xdn = xd + a * dt;
                  if (ground && xn < s.e_m.min - 1e-9) return c0 + dt * s.w_acc * a * a + gamma * fall;
                  const double rn = plane_interp(src, s.e_m, s.edot_mps, std::clamp(xn, s.e_m.min, s.e_m.max),
                                                 std::clamp(xdn, s.edot_mps.min, s.edot_mps.max), fall);
                  const double next = std::min(fall, rn + vlq(t - 1, xn, xdn));
                  return c0 + dt * s.w_acc * a * a + gamma * next;
                };
                minimise(q, s.num.n_controls, s.acc_max_mps2, s.num.refine_iterations, &ub, &qb, &ev[ie]);
              }
              v[ie * nv + iv] = static_cast<float>(qb);
              u[ie * nv + iv] = static_cast<float>(ub);
              res[ie * nv + iv] = static_cast<float>(qb - vlq(t, x, xd));
            }
          }
        },
        1);
    for (auto e : ev) rep.backups += e;
  }
  rep.iterations = 1;
  rep.converged = true;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;

  OwnedTable g;
  g.subsystem = s.axis == SwingSpec::Axis::kX   ? core::tables::Subsystem::kSwingX
                : s.axis == SwingSpec::Axis::kY ? core::tables::Subsystem::kSwingY
                                                : core::tables::Subsystem::kSwingZ;
  g.axes = {s.e_m, s.edot_mps, s.t_td_s};
  g.allocate(2);
  for (int t = 0; t < nt; ++t)
    for (int ie = 0; ie < ne; ++ie)
      for (int iv = 0; iv < nv; ++iv) {
        const std::size_t src = t * plane + static_cast<std::size_t>(ie) * nv + iv;
        const std::size_t dst = (static_cast<std::size_t>(ie) * nv + iv) * nt + t;
        g.fields[0][dst] = V[src];
        g.fields[1][dst] = U[src];
      }
  return g;
}

OwnedTable solve_stand(const StandSpec& s, const SolverOptions& opt, SolveReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  const double dt = s.num.dt_s;
  const int nc = s.c_m.n, nv = s.cdot_mps.n;
  const std::size_t n = static_cast<std::size_t>(nc) * nv;
  const double m = s.model.mass_kg, g = s.model.gravity_mps2, h = s.model.lipm_height_m;
  const double b = 1.0 / (m * h), wsq = s.model.omega_sq(), tau_max = s.cop_max_m * m * g;
  const double gamma = s.model.discount(dt), fall = s.num.fall_value;
  const int K = s.num.n_controls;
  std::vector<float> V(n, 0.0f), Vn(n), U(n, 0.0f);
  std::vector<std::uint8_t> act(n, static_cast<std::uint8_t>(K / 2));
  Pool pool(opt.threads);
  SolveReport rep;
  rep.method = opt.method;
  auto stage = [&](double c, double cd, double tau) {
    return dt * (s.w_tau * tau * tau + s.w_pos * c * c + s.w_vel * cd * cd);
  };
  auto q_of = [&](const float* src, double c, double cd, double tau) {
    double cn, cdn;
    lipm_step(wsq, b, dt, c, cd, tau, &cn, &cdn);
    return stage(c, cd, tau) + gamma * plane_interp(src, s.c_m, s.cdot_mps, cn, cdn, fall);
  };
  auto cand = [&](int k) { return -tau_max + 2.0 * tau_max * k / (K - 1); };
  const int max_it = opt.method == Method::kFast ? opt.max_iterations * 10 : opt.max_iterations * 100;
  int quiet = 0;
  for (int it = 1; it <= max_it; ++it) {
    std::vector<double> res_row(nc, 0.0);
    std::vector<std::uint64_t> ev(nc, 0);
    pool.run(
        nc,
        [&](long bb, long ee) {
          for (long ic = bb; ic < ee; ++ic) {
            const double c = s.c_m.at(static_cast<int>(ic));
            for (int iv = 0; iv < nv; ++iv) {
              const std::size_t i = static_cast<std::size_t>(ic) * nv + iv;
              const double cd = s.cdot_mps.at(iv);
              double ub, qb;
              if (opt.method == Method::kFast) {
                minimise([&](double u) { return q_of(V.data(), c, cd, u); }, K, tau_max,
                         s.num.refine_iterations, &ub, &qb, &ev[ic]);
              } else {
                std::uint64_t z =
                    opt.seed * 0x9E3779B97F4A7C15ull ^ (static_cast<std::uint64_t>(it) << 32) ^ i;
                z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
                z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
                z ^= z >> 31;
                const int kb = static_cast<int>(z % K), ka = act[i];
                const double qa = q_of(V.data(), c, cd, cand(ka)), qr = q_of(V.data(), c, cd, cand(kb));
                act[i] = static_cast<std::uint8_t>(qr < qa ? kb : ka);
                qb = std::min(qa, qr);
                ub = cand(act[i]);
                ev[ic] += 2;
              }
              res_row[ic] = std::max(res_row[ic], std::fabs(qb - V[i]));
              Vn[i] = static_cast<float>(qb);
              U[i] = static_cast<float>(ub);
            }
          }
        },
        1);
    V.swap(Vn);
    double res = 0.0;
    for (double r : res_row) res = std::max(res, r);
    for (auto e : ev) rep.backups += e;
    if (opt.method == Method::kFast) {
      // Policy evaluation sweeps with the improved policy (modified policy iteration).
      for (int k = 0; k < 20; ++k) {
        pool.run(
            nc,
            [&](long bb, long ee) {
              for (long ic = bb; ic < ee; ++ic)
                for (int iv = 0; iv < nv; ++iv) {
                  const std::size_t i = static_cast<std::size_t>(ic) * nv + iv;
                  Vn[i] = static_cast<float>(
                      q_of(V.data(), s.c_m.at(static_cast<int>(ic)), s.cdot_mps.at(iv), U[i]));
                }
            },
            1);
        V.swap(Vn);
        rep.backups += n;
      }
    }
    rep.history.push_back(res);
    rep.iterations = it;
    rep.residual = res;
    if (opt.verbose && (it % 20 == 0))
      std::fprintf(stderr, "  stand iteration %4d max|dV| = %.3e\n", it, res);
    if (opt.method == Method::kFast ? res < opt.tol
                                    : (quiet = res < opt.tol ? quiet + 1 : 0) >= opt.ra_quiet_sweeps) {
      rep.converged = true;
      break;
    }
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  OwnedTable t;
  t.subsystem =
      s.axis == StandSpec::Axis::kX ? core::tables::Subsystem::kStandX : core::tables::Subsystem::kStandY;
  t.axes = {s.c_m, s.cdot_mps};
  t.fields = {V, U};
  return t;
}

namespace {

// Fit one row of values over an axis: vertex at the grid minimum (paper) or through
// three points; curvature a from the neighbours, V ~ v0 + a (u - u0)^2.
void fit_row(const double* v, int n, const AxisSpec& ax, const FitSpec& fit, float* v0, float* u0, float* a) {
  int j = 0;
  for (int i = 1; i < n; ++i)
    if (v[i] < v[j]) j = i;
  const double h = ax.step();
  double curv;
  double uv = ax.at(j), vv = v[j];
  if (j > 0 && j < n - 1) {
    curv = (v[j - 1] - 2.0 * v[j] + v[j + 1]) / (2.0 * h * h);
    if (fit.vertex == FitVertex::kThreePoint && curv > 0.0) {
      const double off = std::clamp((v[j - 1] - v[j + 1]) / (4.0 * h * curv), -0.5 * h, 0.5 * h);
      uv = ax.at(j) + off;
      vv = v[j] - curv * off * off;
    }
  } else if (j == 0) {
    curv = (v[1] - v[0]) / (h * h);
  } else {
    curv = (v[n - 2] - v[n - 1]) / (h * h);
  }
  curv = std::max(curv, fit.min_curvature);
  *v0 = static_cast<float>(vv);
  *u0 = static_cast<float>(uv);
  *a = static_cast<float>(curv);
}

}  // namespace

OwnedTable fit_stance(const OwnedTable& single, const FitSpec& fit) {
  const auto& ax = single.axes;
  if (ax.size() != 4) throw std::runtime_error("fit_stance: needs a 4-D single-support table");
  OwnedTable f;
  f.subsystem = single.subsystem == core::tables::Subsystem::kSagittalSingle
                    ? core::tables::Subsystem::kFitSagittal
                    : core::tables::Subsystem::kFitCoronal;
  f.v_des_mps = single.v_des_mps;
  f.spec_hash = single.spec_hash;
  f.axes = {ax[0], ax[1], ax[2]};
  f.store_float32 = true;
  f.allocate(3);
  const int np = ax[3].n;
  std::vector<double> row(np);
  const std::size_t rows = f.num_points();
  for (std::size_t r = 0; r < rows; ++r) {
    for (int p = 0; p < np; ++p) row[p] = single.fields[0][r * np + p];
    fit_row(row.data(), np, ax[3], fit, &f.fields[0][r], &f.fields[1][r], &f.fields[2][r]);
  }
  return f;
}

OwnedTable fit_swing(const OwnedTable& swing, const FitSpec& fit) {
  const auto& ax = swing.axes;
  if (ax.size() != 3) throw std::runtime_error("fit_swing: needs a 3-D swing table");
  OwnedTable f;
  f.subsystem = swing.subsystem == core::tables::Subsystem::kSwingX ? core::tables::Subsystem::kFitSwingX
                                                                    : core::tables::Subsystem::kFitSwingY;
  f.spec_hash = swing.spec_hash;
  f.axes = {ax[1], ax[2]};
  f.store_float32 = true;
  f.allocate(3);
  const int ne = ax[0].n;
  const std::size_t rest = static_cast<std::size_t>(ax[1].n) * ax[2].n;
  std::vector<double> row(ne);
  for (std::size_t r = 0; r < rest; ++r) {
    for (int e = 0; e < ne; ++e) row[e] = swing.fields[0][e * rest + r];
    fit_row(row.data(), ne, ax[0], fit, &f.fields[0][r], &f.fields[1][r], &f.fields[2][r]);
  }
  return f;
}

OwnedTable decimate(const OwnedTable& t, int axis, int every) {
  if (every <= 1) return t;
  const AxisSpec& a = t.axes.at(axis);
  if ((a.n - 1) % every != 0) throw std::runtime_error("decimate: (n - 1) must be a multiple of the stride");
  OwnedTable o = t;
  o.axes[axis].n = (a.n - 1) / every + 1;
  std::size_t outer = 1, inner = 1;
  for (int k = 0; k < axis; ++k) outer *= t.axes[k].n;
  for (std::size_t k = axis + 1; k < t.axes.size(); ++k) inner *= t.axes[k].n;
  for (std::size_t f = 0; f < t.fields.size(); ++f) {
    o.fields[f].assign(o.num_points(), 0.0f);
    for (std::size_t i = 0; i < outer; ++i)
      for (int j = 0; j < o.axes[axis].n; ++j)
        for (std::size_t k = 0; k < inner; ++k)
          o.fields[f][(i * o.axes[axis].n + j) * inner + k] = t.fields[f][(i * a.n + j * every) * inner + k];
  }
  return o;
}

}  // namespace stride::dp
