// Double-support force distribution: a 10-variable strictly convex QP with 42
// linear inequalities, solved by a primal active-set method (Nocedal & Wright,
// Algorithm 16.3) with a Schur-complement step on a fixed-capacity working set.
#include "stride/core/lowlevel/force_distribution.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace stride::core::lowlevel {
namespace {

constexpr int kN = 10;  // fL(3) fR(3) tLx tLy tRx tRy
constexpr int kNe = 6;  // total force (3), moment about the CoM (3)
// 2 unilateral + 8 friction + 8 CoP + 8 CoP of the known load + 8 corner cuts + 8 drive ratings
constexpr int kNi = 42;
constexpr int kMaxIter = 40;
using VecN = Eigen::Matrix<double, kN, 1>;
using MatN = Eigen::Matrix<double, kN, kN>;
using MatE = Eigen::Matrix<double, kNe, kN>;
using VecE = Eigen::Matrix<double, kNe, 1>;
using MatI = Eigen::Matrix<double, kNi, kN>;
using VecI = Eigen::Matrix<double, kNi, 1>;
using MatW = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kN, kN>;
using VecW = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kN, 1>;

constexpr int fz_index(int foot) { return 3 * foot + 2; }

bool corner_cut(const ForceDistributionConfig& cfg) { return cfg.cop_corner_sum < 2.0 - 1e-9; }

// The drive offset used: within half the limit, so that zero torque meets the rows.
double drive_offset(const AnkleDriveMap& m, int k) {
  const double h = 0.5 * m.limit_Nm(k);
  return std::min(std::max(m.offset_Nm(k), -h), h);
}

bool drive_bounded(const AnkleDriveMap& m, int k) { return m.limit_Nm(k) > 0.0 && m.limit_Nm(k) < 1e9; }

Eigen::Matrix3d skew(const Vec3& r) {
  Eigen::Matrix3d S;
  S << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return S;
}

void build_equalities(const Vec3& rL, const Vec3& rR, MatE& A) {
  A.setZero();
  A.block<3, 3>(0, 0).setIdentity();
  A.block<3, 3>(0, 3).setIdentity();
  A.block<3, 3>(3, 0) = skew(rL);
  A.block<3, 3>(3, 3) = skew(rR);
  A(3, 6) = 1.0;  // tLx
  A(4, 7) = 1.0;  // tLy
  A(3, 8) = 1.0;  // tRx
  A(4, 9) = 1.0;  // tRy
}

void build_inequalities(const ForceDistributionConfig& cfg, const std::array<double, 2>& scale,
                        const std::array<double, 2>& cap_load, const std::array<AnkleDriveMap, 2>* drives,
                        MatI& G, VecI& g) {
  G.setZero();
  g.setZero();
  int r = 0;
  for (int foot = 0; foot < 2; ++foot) {
    const double k = scale[static_cast<std::size_t>(foot)];
    const double mu = k * cfg.mu / std::sqrt(2.0);
    const double wf = k * cfg.cop_margin * cfg.foot_half_width_m;
    const double lf = k * cfg.cop_margin * cfg.foot_half_length_m;
    const int fx = 3 * foot, fy = 3 * foot + 1, fz = 3 * foot + 2;
    const int tx = 6 + 2 * foot, ty = 7 + 2 * foot;
    G(r, fz) = -1.0;  // -fz <= -fz_min
    g(r++) = -cfg.fz_min_N;
    for (int s = -1; s <= 1; s += 2) {
      G(r, fx) = s;  // s fx - mu fz <= 0
      G(r++, fz) = -mu;
      G(r, fy) = s;
      G(r++, fz) = -mu;
      G(r, tx) = s;  // s tx - wf fz <= 0
      G(r++, fz) = -wf;
      G(r, ty) = s;
      G(r++, fz) = -lf;
      G(r, tx) = s;  // s tx <= wf L (the load the foot carries)
      g(r++) = wf * cap_load[static_cast<std::size_t>(foot)];
      G(r, ty) = s;
      g(r++) = lf * cap_load[static_cast<std::size_t>(foot)];
      // Corner cuts: s tx / wf + s2 ty / lf - c fz <= 0 (c >= 2: none; the row
      // would then be the sum of two box rows at the corner, dependent).
      for (int s2 = -1; s2 <= 1; s2 += 2) {
        if (corner_cut(cfg)) {
          G(r, tx) = s / wf;
          G(r, ty) = s2 / lf;
          G(r, fz) = -cfg.cop_corner_sum;
        } else {
          g(r) = 1.0;  // 0 <= 1
        }
        ++r;
      }
      // Drive ratings: s (M_k tau + offset_k) <= limit_k.
      for (int j = 0; j < 2; ++j) {
        const AnkleDriveMap* m = drives != nullptr ? &(*drives)[static_cast<std::size_t>(foot)] : nullptr;
        if (m != nullptr && drive_bounded(*m, j)) {
          G(r, tx) = s * m->M(j, 0);
          G(r, ty) = s * m->M(j, 1);
          g(r) = m->limit_Nm(j) - s * drive_offset(*m, j);
        } else {
          g(r) = 1.0;  // 0 <= 1
        }
        ++r;
      }
    }
  }
}

// min 1/2 x'Hx + q'x  s.t. G x <= g, from the feasible x. Returns iterations.
int active_set(const MatN& H, const VecN& q, const MatI& G, const VecI& g, VecN& x) {
  const Eigen::LLT<MatN> llt(H);
  const MatN Hinv = llt.solve(MatN::Identity());
  std::array<int, kN> work{};
  int nw = 0;
  // Constraints active at the start join the working set (at most kN).
  for (int i = 0; i < kNi && nw < kN; ++i) {
    if (G.row(i).dot(x) >= g(i) - 1e-12) work[static_cast<std::size_t>(nw++)] = i;
  }
  // Keep the working set linearly independent: drop opposite pairs (cannot both be active).
  int it = 0;
  bool full_step = false;  // the last step reached the working set's minimiser
  for (; it < kMaxIter; ++it) {
    const VecN grad = H * x + q;
    VecN p;
    VecW lambda(nw);
    if (nw == 0) {
      p = -(Hinv * grad);
    } else {
      Eigen::Matrix<double, Eigen::Dynamic, kN, 0, kN, kN> Gw(nw, kN);
      for (int k = 0; k < nw; ++k) Gw.row(k) = G.row(work[static_cast<std::size_t>(k)]);
      const Eigen::Matrix<double, Eigen::Dynamic, kN, 0, kN, kN> GH = Gw * Hinv;
      MatW S = GH * Gw.transpose();
      const VecW rhs = -(GH * grad);
      const Eigen::LDLT<MatW> ldlt(S);
      lambda = ldlt.solve(rhs);
      p = -(Hinv * (grad + Gw.transpose() * lambda));
    }
    if (full_step || p.norm() <= 1e-10 * (1.0 + x.norm())) {
      full_step = false;
      // Stationary on the working set: done when all multipliers are >= 0.
      int worst = -1;
      double worst_l = -1e-10;
      for (int k = 0; k < nw; ++k) {
        if (lambda(k) < worst_l) {
          worst_l = lambda(k);
          worst = k;
        }
      }
      if (worst < 0) break;
      work[static_cast<std::size_t>(worst)] = work[static_cast<std::size_t>(nw - 1)];
      --nw;
      continue;
    }
    double alpha = 1.0;
    int block = -1;
    for (int i = 0; i < kNi; ++i) {
      bool in = false;
      for (int k = 0; k < nw; ++k) in = in || work[static_cast<std::size_t>(k)] == i;
      if (in) continue;
      const double gp = G.row(i).dot(p);
      if (gp > 1e-14) {
        const double a = (g(i) - G.row(i).dot(x)) / gp;
        if (a < alpha) {
          alpha = std::max(0.0, a);
          block = i;
        }
      }
    }
    x += alpha * p;
    if (block >= 0 && nw < kN) work[static_cast<std::size_t>(nw++)] = block;
    full_step = block < 0;
  }
  return it + 1;
}

}  // namespace

bool scale_to_drive_limits(const AnkleDriveMap& map, FootWrench& w) noexcept {
  const Eigen::Vector2d tau(w.tau_x_Nm, w.tau_y_Nm);
  double shrink = 1.0;
  for (int k = 0; k < 2; ++k) {
    if (!drive_bounded(map, k)) continue;
    const double lin = map.M.row(k).dot(tau), off = drive_offset(map, k);
    const double lim = map.limit_Nm(k);
    // |shrink lin + off| <= lim, with |off| <= lim / 2.
    if (lin + off > lim) shrink = std::min(shrink, (lim - off) / lin);
    if (lin + off < -lim) shrink = std::min(shrink, (-lim - off) / lin);
  }
  if (shrink >= 1.0) return false;
  w.tau_x_Nm *= shrink;
  w.tau_y_Nm *= shrink;
  return true;
}

bool wrench_feasible(const ForceDistributionConfig& cfg, const FootWrench& w, double tol) noexcept {
  const double fz = w.f_W_N.z();
  const double s = tol * std::max(1.0, std::abs(fz));
  const double mu = cfg.mu / std::sqrt(2.0);
  return fz >= cfg.fz_min_N - s && std::abs(w.f_W_N.x()) <= mu * fz + s &&
         std::abs(w.f_W_N.y()) <= mu * fz + s &&
         std::abs(w.tau_x_Nm) <= cfg.cop_margin * cfg.foot_half_width_m * fz + s &&
         std::abs(w.tau_y_Nm) <= cfg.cop_margin * cfg.foot_half_length_m * fz + s &&
         (!corner_cut(cfg) || std::abs(w.tau_x_Nm) / (cfg.cop_margin * cfg.foot_half_width_m) +
                                      std::abs(w.tau_y_Nm) / (cfg.cop_margin * cfg.foot_half_length_m) <=
                                  cfg.cop_corner_sum * fz + s);
}

Status distribute_forces(const ForceDistributionConfig& cfg, const Vec3& f_des_W_N,
                         const Vec3& n_des_com_W_Nm, const Vec3& c_W_m, const Vec3& p_W_left_m,
                         const Vec3& p_W_right_m, ForceDistribution& out,
                         const std::array<double, 2>& limit_scale_in,
                         const std::array<double, 2>& torque_cap_load_N,
                         const std::array<AnkleDriveMap, 2>* drives) noexcept {
  if (!f_des_W_N.allFinite() || !n_des_com_W_Nm.allFinite() || !c_W_m.allFinite() ||
      !p_W_left_m.allFinite() || !p_W_right_m.allFinite()) {
    return Status::kNonFinite;
  }
  // Scales outside (0, 1] (or NaN) are taken as 1; a floor keeps opposite
  // friction/CoP rows from both being active (the working set stays independent).
  std::array<double, 2> limit_scale = limit_scale_in;
  for (double& k : limit_scale) k = (k > 0.0 && k <= 1.0) ? std::max(k, 1e-3) : 1.0;
  // Loads: NaN or +inf is no cap; a floor keeps opposite rows from both being active.
  std::array<double, 2> cap_load{};
  for (std::size_t i = 0; i < 2; ++i) {
    const double L = torque_cap_load_N[i];
    cap_load[i] = (L >= 0.0 && L < 1e9) ? std::max(L, 1.0) : 1e9;
  }
  const Vec3 rL = p_W_left_m - c_W_m, rR = p_W_right_m - c_W_m;
  MatE A;
  build_equalities(rL, rR, A);
  VecE b;
  b << f_des_W_N, n_des_com_W_Nm;
  MatI G;
  VecI g;
  if (drives != nullptr) {
    for (const AnkleDriveMap& m : *drives) {
      if (!m.M.allFinite() || !m.offset_Nm.allFinite()) return Status::kNonFinite;
    }
  }
  build_inequalities(cfg, limit_scale, cap_load, drives, G, g);
  Eigen::Matrix<double, kNe, 1> k_eq;
  k_eq << cfg.k_eq_force_1pN, cfg.k_eq_force_1pN, cfg.k_eq_force_1pN, cfg.k_eq_moment_1pNm2,
      cfg.k_eq_moment_1pNm2, cfg.k_eq_moment_1pNm2;

  // Starting split: the CoM's projection on the line between the feet (eqs. 28/29).
  const Vec3 d = p_W_right_m - p_W_left_m;
  const double dd = d.head<2>().squaredNorm();
  double w_left = 0.5;
  if (dd > 1e-8) w_left = 1.0 - (c_W_m - p_W_left_m).head<2>().dot(d.head<2>()) / dd;
  const double fz_tot = std::max(f_des_W_N.z(), 2.0 * cfg.fz_min_N);
  w_left = std::min(std::max(w_left, cfg.fz_min_N / fz_tot), 1.0 - cfg.fz_min_N / fz_tot);
  std::array<double, 2> fbar = {w_left * fz_tot, (1.0 - w_left) * fz_tot};

  VecN x = VecN::Zero();
  x(fz_index(0)) = fbar[0];
  x(fz_index(1)) = fbar[1];
  out.iterations = 0;
  for (int pass = 0; pass < 2; ++pass) {
    // Cost: diagonal eq. 39 weights at frozen fz, the split regulariser, the equality penalty.
    VecN wdiag = VecN::Zero();
    VecN lin = VecN::Zero();
    for (int foot = 0; foot < 2; ++foot) {
      const double iz = 1.0 / std::max(fbar[static_cast<std::size_t>(foot)], cfg.fz_min_N);
      wdiag(3 * foot) = iz;
      wdiag(3 * foot + 1) = iz;
      wdiag(6 + 2 * foot) = cfg.a_torque_1pm2 * iz;
      wdiag(7 + 2 * foot) = cfg.a_torque_1pm2 * iz;
      wdiag(fz_index(foot)) = cfg.eps_split_1pN;
      lin(fz_index(foot)) = -2.0 * cfg.eps_split_1pN * fbar[static_cast<std::size_t>(foot)];
    }
    const MatN H = 2.0 * (MatN(wdiag.asDiagonal()) + A.transpose() * k_eq.asDiagonal() * A);
    const VecN q = lin - 2.0 * (A.transpose() * (k_eq.asDiagonal() * b));
    // Feasible start: the previous pass's result (or the frozen split with no shear/torque).
    VecN x0 = (pass == 0) ? x : x;
    for (int i = 0; i < kNi; ++i) {
      if (G.row(i).dot(x0) > g(i) + 1e-9) {
        x0.setZero();
        x0(fz_index(0)) = std::max(fbar[0], cfg.fz_min_N);
        x0(fz_index(1)) = std::max(fbar[1], cfg.fz_min_N);
        break;
      }
    }
    x = x0;
    out.iterations += active_set(H, q, G, g, x);
    fbar = {std::max(x(fz_index(0)), cfg.fz_min_N), std::max(x(fz_index(1)), cfg.fz_min_N)};
  }

  // The active-set iterate meets the limits to round-off (~1e-6 relative,
  // the penalty makes H ill-conditioned); clamp so that they hold exactly.
  auto clamp = [](double v, double lim) { return std::min(std::max(v, -lim), lim); };
  for (int foot = 0; foot < 2; ++foot) {
    const double k = limit_scale[static_cast<std::size_t>(foot)];
    const double mu = k * cfg.mu / std::sqrt(2.0);
    const double wf = k * cfg.cop_margin * cfg.foot_half_width_m;
    const double lf = k * cfg.cop_margin * cfg.foot_half_length_m;
    const double fz = std::max(x(fz_index(foot)), cfg.fz_min_N);
    x(fz_index(foot)) = fz;
    x(3 * foot) = clamp(x(3 * foot), mu * fz);
    x(3 * foot + 1) = clamp(x(3 * foot + 1), mu * fz);
    const double L = std::min(fz, cap_load[static_cast<std::size_t>(foot)]);
    x(6 + 2 * foot) = clamp(x(6 + 2 * foot), wf * L);
    x(7 + 2 * foot) = clamp(x(7 + 2 * foot), lf * L);
    const double sum = std::abs(x(6 + 2 * foot)) / wf + std::abs(x(7 + 2 * foot)) / lf;
    if (corner_cut(cfg) && sum > cfg.cop_corner_sum * fz) {
      const double shrink = cfg.cop_corner_sum * fz / sum;
      x(6 + 2 * foot) *= shrink;
      x(7 + 2 * foot) *= shrink;
    }
    FootWrench& fw = out.foot[static_cast<std::size_t>(foot)];
    fw.f_W_N = x.segment<3>(3 * foot);
    fw.tau_x_Nm = x(6 + 2 * foot);
    fw.tau_y_Nm = x(7 + 2 * foot);
    if (drives != nullptr) {
      scale_to_drive_limits((*drives)[static_cast<std::size_t>(foot)], fw);
      x(6 + 2 * foot) = fw.tau_x_Nm;
      x(7 + 2 * foot) = fw.tau_y_Nm;
    }
  }
  const VecE achieved = A * x;
  out.f_total_W_N = achieved.head<3>();
  out.n_total_com_W_Nm = achieved.tail<3>();
  out.residual_force_N = (achieved.head<3>() - b.head<3>()).norm();
  out.residual_moment_Nm = (achieved.tail<3>() - b.tail<3>()).norm();
  if (out.residual_force_N > cfg.infeasible_tol_N || out.residual_moment_Nm > cfg.infeasible_tol_N) {
    return Status::kInfeasible;
  }
  return Status::kOk;
}

}  // namespace stride::core::lowlevel
