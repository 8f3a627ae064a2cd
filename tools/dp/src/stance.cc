// Stance DP (sagittal / coronal): single support {c, cdot, t_td, p_td} and double
// support {c, cdot, t_t}, coupled by touchdown and lift-off. Two solvers:
//  - fast: t_td and t_t count down by exactly one grid step per DP step, so each
//    layer depends only on the layer below. One outer iteration = touchdown layer
//    (from double support), single-support layers bottom-up, lift-off layer (min
//    over p_td), double-support layers bottom-up; repeat until max |dV| < tol.
//  - random action (the paper's): Jacobi sweeps over all points, each comparing
//    the stored best action with one random candidate.
// The (c, cdot) dynamics do not depend on t or p_td, so the interpolation stencil
// of every (grid point, candidate) is precomputed once per phase.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "parallel.h"
#include "stride/dp/solver.h"

namespace stride::dp {
namespace {

struct Stencil {
  std::int32_t idx;  // ic0 * nv + iv0, or -1: leaves the grid
  float w00, w01, w10, w11;
};

bool locate(const AxisSpec& a, double x, int* i, double* f) {
  const double h = a.step();
  const double u = (x - a.min) / h;
  const double eps = 1e-9;
  if (u < -eps || u > (a.n - 1) + eps) return false;
  int i0 = static_cast<int>(std::floor(u));
  i0 = std::clamp(i0, 0, a.n - 2);
  *i = i0;
  *f = std::clamp(u - i0, 0.0, 1.0);
  return true;
}

Stencil make_stencil(const AxisSpec& ac, const AxisSpec& av, double c, double cd) {
  int i, j;
  double fc, fv;
  if (!locate(ac, c, &i, &fc) || !locate(av, cd, &j, &fv)) return Stencil{-1, 0, 0, 0, 0};
  return Stencil{i * av.n + j, static_cast<float>((1 - fc) * (1 - fv)), static_cast<float>((1 - fc) * fv),
                 static_cast<float>(fc * (1 - fv)), static_cast<float>(fc * fv)};
}

inline double apply(const Stencil& s, const float* plane, int nv, double fall) {
  if (s.idx < 0) return fall;
  const float* p = plane + s.idx;
  return s.w00 * p[0] + s.w01 * p[1] + s.w10 * p[nv] + s.w11 * p[nv + 1];
}

void check_time_axis(const AxisSpec& a, double dt, const char* what) {
  if (std::fabs(a.min) > 1e-12 || a.n < 2 || std::fabs(a.step() - dt) > 1e-9 * std::max(1.0, dt)) {
    throw std::runtime_error(std::string(what) + ": axis must start at 0 with step dt_s");
  }
}

struct Phase {
  // Dynamics of one phase: cddot = omega_sq c + b tau, exact over dt:
  // c' = a00 c + a01 cd + b0 tau, cd' = a10 c + a11 cd + b1 tau.
  double omega_sq = 0.0, b = 0.0, tau_max = 0.0;
  double a00 = 1, a01 = 0, a10 = 0, a11 = 1, b0 = 0, b1 = 0;
  std::vector<double> u;    // candidates
  std::vector<Stencil> st;  // [point * K + k]
  std::vector<float> cost;  // [point * K + k], dt * stage cost
};

class StanceSolver {
 public:
  StanceSolver(const StanceSpec& s, double vref, const SolverOptions& o)
      : s_(s), vref_(vref), opt_(o), pool_(o.threads) {
    const double dt = s.num.dt_s;
    check_time_axis(s.t_td_s, dt, "t_td_s");
    check_time_axis(s.t_t_s, dt, "t_t_s");
    nc_ = s.c_m.n;
    nv_ = s.cdot_mps.n;
    nt_ = s.t_td_s.n;
    np_ = s.p_td_m.n;
    ntt_ = s.t_t_s.n;
    K_ = s.num.n_controls;
    if (nc_ < 2 || nv_ < 2 || np_ < 1 || K_ < 2) throw std::runtime_error("stance: grid too small");
    nom_ds_ = static_cast<int>(std::lround(s.nominal_ds_s / dt));
    nom_ss_ = static_cast<int>(std::lround(s.nominal_ss_s / dt));
    if (nom_ds_ < 1 || nom_ds_ >= ntt_ || nom_ss_ < 1 || nom_ss_ >= nt_) {
      throw std::runtime_error("stance: nominal phase durations must lie inside the time axes");
    }
    gamma_ = s.model.discount(dt);
    mirror_ = s.plane == StanceSpec::Plane::kCoronal ? -1.0 : 1.0;
    const double m = s.model.mass_kg, g = s.model.gravity_mps2, h = s.model.lipm_height_m;
    make_phase(&ss_, s.model.omega_sq(), 1.0 / (m * h), s.cop_max_m * m * g);
    make_phase(&ds_, 0.0, 1.0 / (m * h), s.ds_cop_max_m * m * g);
    plane_ = static_cast<std::size_t>(nc_) * nv_;
    vss_.assign(plane_ * nt_ * np_, 0.0f);
    uss_.assign(vss_.size(), 0.0f);
    vds_.assign(plane_ * ntt_, 0.0f);
    uds_.assign(vds_.size(), 0.0f);
  }

  /// Change the velocity reference (sagittal v_des) keeping the current values as the
  /// starting guess of the next solve (warm start across a v_des set).
  void set_vref(double v) {
    vref_ = v;
    for (Phase* ph : {&ss_, &ds_}) {
      for (int ic = 0; ic < nc_; ++ic)
        for (int iv = 0; iv < nv_; ++iv)
          for (int k = 0; k < K_; ++k) {
            const std::size_t q = (static_cast<std::size_t>(ic) * nv_ + iv) * K_ + k;
            ph->cost[q] = static_cast<float>(stage(s_.c_m.at(ic), s_.cdot_mps.at(iv), ph->u[k]));
          }
    }
  }

  StanceResult solve() {
    const auto t0 = std::chrono::steady_clock::now();
    StanceResult r;
    r.report.method = opt_.method;
    if (opt_.method == Method::kFast) {
      fast(&r.report);
    } else {
      random_action(&r.report);
    }
    r.report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    export_tables(&r);
    return r;
  }

 private:
  void make_phase(Phase* ph, double omega_sq, double b, double tau_max) {
    ph->omega_sq = omega_sq;
    ph->b = b;
    ph->tau_max = tau_max;
    lipm_step(omega_sq, b, s_.num.dt_s, 1.0, 0.0, 0.0, &ph->a00, &ph->a10);
    lipm_step(omega_sq, b, s_.num.dt_s, 0.0, 1.0, 0.0, &ph->a01, &ph->a11);
    lipm_step(omega_sq, b, s_.num.dt_s, 0.0, 0.0, 1.0, &ph->b0, &ph->b1);
    ph->u.resize(K_);
    for (int k = 0; k < K_; ++k) ph->u[k] = -tau_max + 2.0 * tau_max * k / (K_ - 1);
    ph->st.resize(static_cast<std::size_t>(nc_) * nv_ * K_);
    ph->cost.resize(ph->st.size());
    for (int ic = 0; ic < nc_; ++ic) {
      for (int iv = 0; iv < nv_; ++iv) {
        const double c = s_.c_m.at(ic), cd = s_.cdot_mps.at(iv);
        for (int k = 0; k < K_; ++k) {
          const std::size_t q = (static_cast<std::size_t>(ic) * nv_ + iv) * K_ + k;
          double cn, cdn;
          lipm_step(omega_sq, b, s_.num.dt_s, c, cd, ph->u[k], &cn, &cdn);
          ph->st[q] = make_stencil(s_.c_m, s_.cdot_mps, cn, cdn);
          ph->cost[q] = static_cast<float>(stage(c, cd, ph->u[k]));
        }
      }
    }
  }

  // Distance beyond the leg's reach (0 within it or without a reach limit).
  double over_reach(double d) const {
    const double x = std::fabs(d) - s_.reach_m;
    return s_.reach_m > 0.0 && x > 0.0 ? x : 0.0;
  }

  double stage(double c, double cd, double tau) const {
    const double ep = c - s_.pos_ref_m, ev = cd - vref_, r = over_reach(c);
    return s_.num.dt_s *
           (s_.w_tau * tau * tau + s_.w_pos * ep * ep + s_.w_vel * ev * ev + s_.w_reach * r * r);
  }

  double q_cont(const Phase& ph, const float* src, int ic, int iv, double u) const {
    const double c = s_.c_m.at(ic), cd = s_.cdot_mps.at(iv);
    const double cn = ph.a00 * c + ph.a01 * cd + ph.b0 * u, cdn = ph.a10 * c + ph.a11 * cd + ph.b1 * u;
    return stage(c, cd, u) +
           gamma_ * apply(make_stencil(s_.c_m, s_.cdot_mps, cn, cdn), src, nv_, s_.num.fall_value);
  }

  // Bellman backup of one plane (all (ic, iv)) from the plane below. Returns max |dV|.
  double backup_plane(const Phase& ph, const float* src, float* v, float* u, std::uint64_t* evals) const {
    double res = 0.0;
    const double fall = s_.num.fall_value;
    std::uint64_t n_ev = 0;
    double q[64];
    for (int ic = 0; ic < nc_; ++ic) {
      for (int iv = 0; iv < nv_; ++iv) {
        const std::size_t pt = static_cast<std::size_t>(ic) * nv_ + iv;
        const Stencil* st = &ph.st[pt * K_];
        const float* cost = &ph.cost[pt * K_];
        int best = 0;
        for (int k = 0; k < K_; ++k) {
          q[k] = cost[k] + gamma_ * apply(st[k], src, nv_, fall);
          if (q[k] < q[best]) best = k;
        }
        n_ev += K_;
        double qb = q[best], ub = ph.u[best];
        if (s_.num.refine_iterations > 0 && best > 0 && best < K_ - 1) {
          double h = ph.u[1] - ph.u[0];
          double ql = q[best - 1], qr = q[best + 1];
          for (int it = 0; it < s_.num.refine_iterations; ++it) {
            if (it > 0) {
              h *= 0.5;
              ql = q_cont(ph, src, ic, iv, ub - h);
              qr = q_cont(ph, src, ic, iv, ub + h);
              n_ev += 2;
            }
            const double den = ql - 2.0 * qb + qr;
            if (!(den > 1e-15)) break;
            const double uc = std::clamp(ub - 0.5 * h * (qr - ql) / den, ub - h, ub + h);
            const double qc = q_cont(ph, src, ic, iv, uc);
            ++n_ev;
            if (qc < qb) {
              qb = qc;
              ub = uc;
            }
          }
        }
        res = std::max(res, std::fabs(qb - v[pt]));
        v[pt] = static_cast<float>(qb);
        u[pt] = static_cast<float>(ub);
      }
    }
    *evals += n_ev;
    return res;
  }

  // Touchdown layer t_td = 0 of single support from double support at nominal_ds.
  double touchdown_layer(const float* vds_src, const float* uds_src, float* v, float* u) const {
    double res = 0.0;
    for (int p = 0; p < np_; ++p) {
      const double ptd = s_.p_td_m.at(p);
      const double pen = ptd < s_.td_min_m ? s_.td_weight * (s_.td_min_m - ptd) * (s_.td_min_m - ptd) : 0.0;
      for (int ic = 0; ic < nc_; ++ic) {
        for (int iv = 0; iv < nv_; ++iv) {
          const double c = s_.c_m.at(ic), cd = s_.cdot_mps.at(iv);
          const double c2 = mirror_ * (c - ptd), cd2 = mirror_ * cd;
          const Stencil st = make_stencil(s_.c_m, s_.cdot_mps, c2, cd2);
          const std::size_t i =
              static_cast<std::size_t>(p) * plane_ + static_cast<std::size_t>(ic) * nv_ + iv;
          // Reach: the new leg at touchdown, the old stance (trailing) leg at the nominal lift-off.
          const double rl = over_reach(ptd - c), rt = over_reach(c + cd * s_.nominal_ds_s);
          const double val =
              apply(st, vds_src, nv_, s_.num.fall_value) + pen + s_.w_reach_td * (rl * rl + rt * rt);
          res = std::max(res, std::fabs(val - v[i]));
          v[i] = static_cast<float>(val);
          u[i] = static_cast<float>(st.idx < 0 ? 0.0 : mirror_ * apply(st, uds_src, nv_, 0.0));
        }
      }
    }
    return res;
  }

  // Lift-off layer t_t = 0 of double support: min over p_td of single support at nominal_ss.
  double liftoff_layer(const float* vss_nom, const float* uss_nom, float* v, float* u) const {
    double res = 0.0;
    for (std::size_t pt = 0; pt < plane_; ++pt) {
      int best = 0;
      for (int p = 1; p < np_; ++p) {
        if (vss_nom[p * plane_ + pt] < vss_nom[best * plane_ + pt]) best = p;
      }
      const double val = vss_nom[best * plane_ + pt];
      res = std::max(res, std::fabs(val - v[pt]));
      v[pt] = static_cast<float>(val);
      u[pt] = uss_nom[best * plane_ + pt];
    }
    return res;
  }

  float* ss(int t, int p) { return &vss_[(static_cast<std::size_t>(t) * np_ + p) * plane_]; }
  float* uss(int t, int p) { return &uss_[(static_cast<std::size_t>(t) * np_ + p) * plane_]; }
  float* ds(int t) { return &vds_[static_cast<std::size_t>(t) * plane_]; }
  float* uds(int t) { return &uds_[static_cast<std::size_t>(t) * plane_]; }

  void fast(SolveReport* rep) {
    // Only layers t_td <= nominal_ss and t_t <= nominal_ds feed the step cycle; the
    // layers above are read by the coordinator only and are computed once at the end.
    std::vector<double> res_p(np_);
    std::vector<std::uint64_t> ev(np_, 0);
    auto ss_layers = [&](int t_lo, int t_hi) {
      double res = 0.0;
      for (int t = t_lo; t <= t_hi; ++t) {
        pool_.run(
            np_,
            [&](long b, long e) {
              for (long p = b; p < e; ++p)
                res_p[p] = backup_plane(ss_, ss(t - 1, p), ss(t, p), uss(t, p), &ev[p]);
            },
            1);
        for (int p = 0; p < np_; ++p) res = std::max(res, res_p[p]);
      }
      return res;
    };
    auto ds_layers = [&](int t_lo, int t_hi) {
      double res = 0.0;
      std::uint64_t e = 0;
      for (int t = t_lo; t <= t_hi; ++t) res = std::max(res, backup_plane(ds_, ds(t - 1), ds(t), uds(t), &e));
      rep->backups += e;
      return res;
    };
    for (int it = 1; it <= opt_.max_iterations; ++it) {
      double res = touchdown_layer(ds(nom_ds_), uds(nom_ds_), ss(0, 0), uss(0, 0));
      res = std::max(res, ss_layers(1, nom_ss_));
      res = std::max(res, liftoff_layer(ss(nom_ss_, 0), uss(nom_ss_, 0), ds(0), uds(0)));
      res = std::max(res, ds_layers(1, nom_ds_));
      rep->history.push_back(res);
      rep->iterations = it;
      rep->residual = res;
      if (opt_.verbose) std::fprintf(stderr, "  fast outer %3d  max|dV| = %.3e\n", it, res);
      if (res < opt_.tol) {
        rep->converged = true;
        break;
      }
    }
    if (nom_ss_ + 1 < nt_) (void)ss_layers(nom_ss_ + 1, nt_ - 1);
    if (nom_ds_ + 1 < ntt_) (void)ds_layers(nom_ds_ + 1, ntt_ - 1);
    for (auto e : ev) rep->backups += e;
  }

  // Random-action value iteration (Jacobi). Actions are candidate indices.
  void random_action(SolveReport* rep) {
    const std::size_t nss = vss_.size(), nds = vds_.size();
    std::vector<float> vss_new(nss), vds_new(nds);
    std::vector<std::uint8_t> ass(nss, static_cast<std::uint8_t>(K_ / 2)),
        ads(nds, static_cast<std::uint8_t>(K_ / 2));
    const double fall = s_.num.fall_value;
    int quiet = 0;
    const int max_sweeps = opt_.max_iterations * 100;
    auto rnd = [&](std::uint64_t sweep, std::uint64_t i) {
      std::uint64_t z =
          opt_.seed * 0x9E3779B97F4A7C15ull + sweep * 0xBF58476D1CE4E5B9ull + i * 0x94D049BB133111EBull;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      z ^= z >> 31;
      return static_cast<int>(z % static_cast<std::uint64_t>(K_));
    };
    for (int sw = 1; sw <= max_sweeps; ++sw) {
      // Single support, layers t >= 1 from the old values of layer t-1.
      const long nrows = static_cast<long>(nt_ - 1) * np_;
      std::vector<double> res_row(nrows, 0.0);
      pool_.run(
          nrows,
          [&](long b, long e) {
            for (long r = b; r < e; ++r) {
              const int t = 1 + static_cast<int>(r / np_), p = static_cast<int>(r % np_);
              const float* src = ss(t - 1, p);
              const std::size_t base = (static_cast<std::size_t>(t) * np_ + p) * plane_;
              double res = 0.0;
              for (std::size_t pt = 0; pt < plane_; ++pt) {
                const std::size_t i = base + pt;
                const int ka = ass[i], kb = rnd(sw, i);
                const double qa =
                    ss_.cost[pt * K_ + ka] + gamma_ * apply(ss_.st[pt * K_ + ka], src, nv_, fall);
                const double qb =
                    ss_.cost[pt * K_ + kb] + gamma_ * apply(ss_.st[pt * K_ + kb], src, nv_, fall);
                const int k = qb < qa ? kb : ka;
                const double q = qb < qa ? qb : qa;
                ass[i] = static_cast<std::uint8_t>(k);
                res = std::max(res, std::fabs(q - vss_[i]));
                vss_new[i] = static_cast<float>(q);
                uss_[i] = static_cast<float>(ss_.u[k]);
              }
              res_row[r] = res;
            }
          },
          1);
      double res = 0.0;
      for (double x : res_row) res = std::max(res, x);
      // Double support layers t >= 1.
      for (int t = 1; t < ntt_; ++t) {
        const float* src = ds(t - 1);
        for (std::size_t pt = 0; pt < plane_; ++pt) {
          const std::size_t i = static_cast<std::size_t>(t) * plane_ + pt;
          const int ka = ads[i], kb = rnd(sw, nss + i);
          const double qa = ds_.cost[pt * K_ + ka] + gamma_ * apply(ds_.st[pt * K_ + ka], src, nv_, fall);
          const double qb = ds_.cost[pt * K_ + kb] + gamma_ * apply(ds_.st[pt * K_ + kb], src, nv_, fall);
          const int k = qb < qa ? kb : ka;
          const double q = qb < qa ? qb : qa;
          ads[i] = static_cast<std::uint8_t>(k);
          res = std::max(res, std::fabs(q - vds_[i]));
          vds_new[i] = static_cast<float>(q);
          uds_[i] = static_cast<float>(ds_.u[k]);
        }
      }
      // Transition layers from the old values.
      std::vector<float> tmp_u(plane_ * np_);
      std::copy(vss_.begin(), vss_.begin() + plane_ * np_, vss_new.begin());
      res = std::max(res, touchdown_layer(ds(nom_ds_), uds(nom_ds_), vss_new.data(), uss(0, 0)));
      std::copy(vds_.begin(), vds_.begin() + plane_, vds_new.begin());
      res = std::max(res, liftoff_layer(ss(nom_ss_, 0), uss(nom_ss_, 0), vds_new.data(), uds(0)));
      vss_.swap(vss_new);
      vds_.swap(vds_new);
      rep->backups += 2 * (static_cast<std::uint64_t>(nt_ - 1) * np_ + (ntt_ - 1)) * plane_;
      rep->history.push_back(res);
      rep->iterations = sw;
      rep->residual = res;
      if (opt_.verbose && (sw % 50 == 0))
        std::fprintf(stderr, "  random-action sweep %5d  max|dV| = %.3e\n", sw, res);
      quiet = res < opt_.tol ? quiet + 1 : 0;
      if (quiet >= opt_.ra_quiet_sweeps) {
        rep->converged = true;
        break;
      }
    }
  }

  void export_tables(StanceResult* r) const {
    const bool sag = s_.plane == StanceSpec::Plane::kSagittal;
    OwnedTable& a = r->single;
    a.subsystem = sag ? core::tables::Subsystem::kSagittalSingle : core::tables::Subsystem::kCoronalSingle;
    a.v_des_mps = sag ? static_cast<float>(vref_) : 0.0f;
    a.axes = {s_.c_m, s_.cdot_mps, s_.t_td_s, s_.p_td_m};
    a.allocate(2);
    // internal [t][p][c][v] -> contract [c][v][t][p]
    for (int t = 0; t < nt_; ++t)
      for (int p = 0; p < np_; ++p)
        for (int ic = 0; ic < nc_; ++ic)
          for (int iv = 0; iv < nv_; ++iv) {
            const std::size_t src =
                (static_cast<std::size_t>(t) * np_ + p) * plane_ + static_cast<std::size_t>(ic) * nv_ + iv;
            const std::size_t dst = ((static_cast<std::size_t>(ic) * nv_ + iv) * nt_ + t) * np_ + p;
            a.fields[0][dst] = vss_[src];
            a.fields[1][dst] = uss_[src];
          }
    OwnedTable& d = r->dbl;
    d.subsystem = sag ? core::tables::Subsystem::kSagittalDouble : core::tables::Subsystem::kCoronalDouble;
    d.v_des_mps = a.v_des_mps;
    d.axes = {s_.c_m, s_.cdot_mps, s_.t_t_s};
    d.allocate(2);
    for (int t = 0; t < ntt_; ++t)
      for (int ic = 0; ic < nc_; ++ic)
        for (int iv = 0; iv < nv_; ++iv) {
          const std::size_t src =
              static_cast<std::size_t>(t) * plane_ + static_cast<std::size_t>(ic) * nv_ + iv;
          const std::size_t dst = (static_cast<std::size_t>(ic) * nv_ + iv) * ntt_ + t;
          d.fields[0][dst] = vds_[src];
          d.fields[1][dst] = uds_[src];
        }
  }

  const StanceSpec& s_;
  double vref_;
  SolverOptions opt_;
  Pool pool_;
  int nc_ = 0, nv_ = 0, nt_ = 0, np_ = 0, ntt_ = 0, K_ = 0, nom_ds_ = 0, nom_ss_ = 0;
  std::size_t plane_ = 0;
  double gamma_ = 1.0, mirror_ = 1.0;
  Phase ss_, ds_;
  std::vector<float> vss_, uss_, vds_, uds_;
};

}  // namespace

void lipm_step(double omega_sq, double b, double dt, double c, double cd, double u, double* c_next,
               double* cd_next) {
  if (omega_sq <= 0.0) {
    const double a = b * u;
    *c_next = c + cd * dt + 0.5 * a * dt * dt;
    *cd_next = cd + a * dt;
    return;
  }
  // cddot = w^2 (c + b u / w^2): exact solution about the shifted origin.
  const double w = std::sqrt(omega_sq);
  const double off = b * u / omega_sq;
  const double e0 = c + off;
  const double ch = std::cosh(w * dt), sh = std::sinh(w * dt);
  *c_next = e0 * ch + cd / w * sh - off;
  *cd_next = e0 * w * sh + cd * ch;
}

StanceResult solve_stance(const StanceSpec& spec, double vel_ref_mps, const SolverOptions& opt) {
  if (spec.num.n_controls > 64) throw std::runtime_error("stance: at most 64 candidate controls");
  StanceSolver s(spec, vel_ref_mps, opt);
  return s.solve();
}

std::vector<StanceResult> solve_stance_set(const StanceSpec& spec, const std::vector<double>& vel_refs_mps,
                                           const SolverOptions& opt) {
  if (spec.num.n_controls > 64) throw std::runtime_error("stance: at most 64 candidate controls");
  std::vector<StanceResult> out;
  if (vel_refs_mps.empty()) return out;
  StanceSolver s(spec, vel_refs_mps.front(), opt);
  for (double v : vel_refs_mps) {
    s.set_vref(v);
    out.push_back(s.solve());
  }
  return out;
}

}  // namespace stride::dp
