#pragma once
/// @file
/// A small dense QP solver with compile-time sizes and no heap:
///
///   minimise 1/2 x' H x + g' x   subject to   A x = b,   lb <= C x <= ub
///
/// with H symmetric positive definite (N x N), ME equality rows and MI two-sided
/// inequality rows (a bound of +-infinity is absent; lb_i == ub_i makes row i an
/// equality). Method: the Goldfarb-Idnani dual active-set method (Math. Prog. 27,
/// 1983), in the factorised form of Powell's and Di Gaspero's QuadProg++: start at
/// the unconstrained minimum, add the equalities, then repeatedly add the most
/// violated inequality (by distance, |C_i| normalised), dropping active ones whose
/// multiplier would change sign. It needs no feasible start and proves
/// infeasibility (no primal or dual step can reduce a violation).
///
/// RT contract: solve() uses only fixed-size Eigen objects on the stack (no heap,
/// no exceptions); its work is bounded by max_iterations (each iteration is one
/// constraint added or dropped, O(N^2)).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace stride::core::dcm {

enum class QpStatus : std::uint8_t {
  kOk = 0,
  kInfeasible,     ///< the constraints have no common point (or equalities contradict)
  kMaxIterations,  ///< iteration limit reached; x is the last (dual-feasible, primal-infeasible) iterate
  kNotConvex,      ///< H is not positive definite (Cholesky failed)
  kInvalid,        ///< a non-finite entry, or lb_i > ub_i
};

/// The problem data (fixed sizes; ME or MI may be 0).
template <int N, int ME, int MI>
struct QpProblem {
  Eigen::Matrix<double, N, N> H = Eigen::Matrix<double, N, N>::Identity();
  Eigen::Matrix<double, N, 1> g = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, ME, N> A = Eigen::Matrix<double, ME, N>::Zero();
  Eigen::Matrix<double, ME, 1> b = Eigen::Matrix<double, ME, 1>::Zero();
  Eigen::Matrix<double, MI, N> C = Eigen::Matrix<double, MI, N>::Zero();
  Eigen::Matrix<double, MI, 1> lb =
      Eigen::Matrix<double, MI, 1>::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Matrix<double, MI, 1> ub =
      Eigen::Matrix<double, MI, 1>::Constant(std::numeric_limits<double>::infinity());
};

/// The solution. Multipliers satisfy H x + g + A' lambda_eq + C' lambda_in = 0 with
/// lambda_in_i >= 0 where the upper bound is active, <= 0 at the lower bound, 0 if inactive.
template <int N, int ME, int MI>
struct QpResult {
  QpStatus status = QpStatus::kInvalid;
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, ME, 1> lambda_eq = Eigen::Matrix<double, ME, 1>::Zero();
  Eigen::Matrix<double, MI, 1> lambda_in = Eigen::Matrix<double, MI, 1>::Zero();
  double objective = 0.0;  ///< 1/2 x'Hx + g'x
  int iterations = 0;      ///< constraints added or dropped in the inequality phase
  int num_active = 0;      ///< active constraints at the end (equalities included)
};

/// Tolerances of the solver (relative; defaults suit problems scaled to O(1)).
struct QpSettings {
  int max_iterations = 50;
  /// A constraint counts as violated when its signed distance is below -feas_tol (1 + |bound|)/|C_i|.
  double feas_tol = 1e-9;
  /// A new normal counts as dependent on the active ones when the part of it the
  /// active set leaves free is below dep_tol of the whole (in the H^-1 metric).
  double dep_tol = 1e-9;
};

namespace detail {

// Adds the constraint whose J'n is d to the factorisation (QuadProg++'s add_constraint):
// Givens rotations zero d[iq+1..N-1], applied to J's columns; d[0..iq] becomes R's new column.
template <int N>
bool qp_add(Eigen::Matrix<double, N, N>& R, Eigen::Matrix<double, N, N>& J, Eigen::Matrix<double, N, 1>& d,
            int& iq, double& r_norm) noexcept {
  for (int j = N - 1; j >= iq + 1; --j) {
    double cc = d(j - 1), ss = d(j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    d(j) = 0.0;
    ss /= h;
    cc /= h;
    if (cc < 0.0) {
      cc = -cc;
      ss = -ss;
      d(j - 1) = -h;
    } else {
      d(j - 1) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = 0; k < N; ++k) {
      const double t1 = J(k, j - 1), t2 = J(k, j);
      J(k, j - 1) = t1 * cc + t2 * ss;
      J(k, j) = xny * (t1 + J(k, j - 1)) - t2;
    }
  }
  ++iq;
  for (int i = 0; i < iq; ++i) R(i, iq - 1) = d(i);
  if (std::abs(d(iq - 1)) <= std::numeric_limits<double>::epsilon() * r_norm) return false;
  r_norm = std::max(r_norm, std::abs(d(iq - 1)));
  return true;
}

// Removes the active constraint at position qq (QuadProg++'s delete_constraint):
// shifts R's columns, the active list and the multipliers (including the pending one
// at iq), then restores R's triangular form with Givens rotations on R and J.
template <int N>
void qp_drop(Eigen::Matrix<double, N, N>& R, Eigen::Matrix<double, N, N>& J, std::array<int, N + 1>& act,
             std::array<double, N + 1>& u, int& iq, int qq) noexcept {
  for (int i = qq; i < iq - 1; ++i) {
    act[static_cast<std::size_t>(i)] = act[static_cast<std::size_t>(i + 1)];
    u[static_cast<std::size_t>(i)] = u[static_cast<std::size_t>(i + 1)];
    R.col(i) = R.col(i + 1);
  }
  act[static_cast<std::size_t>(iq - 1)] = act[static_cast<std::size_t>(iq)];
  u[static_cast<std::size_t>(iq - 1)] = u[static_cast<std::size_t>(iq)];
  act[static_cast<std::size_t>(iq)] = 0;
  u[static_cast<std::size_t>(iq)] = 0.0;
  R.col(iq - 1).setZero();
  --iq;
  for (int j = qq; j < iq; ++j) {
    double cc = R(j, j), ss = R(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    cc /= h;
    ss /= h;
    R(j + 1, j) = 0.0;
    if (cc < 0.0) {
      R(j, j) = -h;
      cc = -cc;
      ss = -ss;
    } else {
      R(j, j) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int k = j + 1; k < iq; ++k) {
      const double t1 = R(j, k), t2 = R(j + 1, k);
      R(j, k) = t1 * cc + t2 * ss;
      R(j + 1, k) = xny * (t1 + R(j, k)) - t2;
    }
    for (int k = 0; k < N; ++k) {
      const double t1 = J(k, j), t2 = J(k, j + 1);
      J(k, j) = t1 * cc + t2 * ss;
      J(k, j + 1) = xny * (J(k, j) + t1) - t2;
    }
  }
}

}  // namespace detail

/// Solves the QP. Constraint codes inside: equality row j is -(j + 1), an
/// inequality row i held as an equality (lb == ub) is -(ME + i + 1), the lower
/// side of row i is 2 i, the upper side 2 i + 1. RT-safe.
template <int N, int ME, int MI>
QpStatus solve_qp(const QpProblem<N, ME, MI>& p, QpResult<N, ME, MI>& res,
                  const QpSettings& set = {}) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  res = QpResult<N, ME, MI>{};
  res.status = QpStatus::kInvalid;

  if (!p.H.allFinite() || !p.g.allFinite() || !p.A.allFinite() || !p.b.allFinite() || !p.C.allFinite()) {
    return res.status;
  }
  for (int i = 0; i < MI; ++i) {
    if (std::isnan(p.lb(i)) || std::isnan(p.ub(i)) || p.lb(i) > p.ub(i) || p.lb(i) == kInf ||
        p.ub(i) == -kInf) {
      return res.status;
    }
  }

  const Eigen::LLT<Mat> llt(p.H);
  if (llt.info() != Eigen::Success) {
    res.status = QpStatus::kNotConvex;
    return res.status;
  }
  // J = L^-T, so J J' = H^-1; the active set's normals are kept as J' N = [R; 0].
  Mat J = llt.matrixU().solve(Mat::Identity());
  Mat R = Mat::Zero();
  double r_norm = 1.0;
  Vec x = -(J * (J.transpose() * p.g));
  std::array<int, N + 1> act{};
  std::array<double, N + 1> u{};
  int iq = 0;

  // Normal n and residual s(x) (>= 0 feasible for inequalities, 0 for equalities) of a code.
  auto normal = [&](int code, Vec& n, double& bound) {
    if (code < 0) {
      const int j = -code - 1;
      if (j < ME) {
        if constexpr (ME > 0) {
          n = p.A.row(j).transpose();
          bound = p.b(j);
        }
      } else {
        n = p.C.row(j - ME).transpose();
        bound = p.lb(j - ME);
      }
    } else {
      const int i = code / 2;
      if (code % 2 == 0) {
        n = p.C.row(i).transpose();
        bound = p.lb(i);
      } else {
        n = -p.C.row(i).transpose();
        bound = -p.ub(i);
      }
    }
  };

  // The step directions for normal n: z (primal, in the free space) and r (dual, on the active set).
  Vec d, z, r;
  auto directions = [&](const Vec& n) {
    d = J.transpose() * n;
    z.setZero();
    for (int k = iq; k < N; ++k) z += J.col(k) * d(k);
    r.setZero();
    for (int i = iq - 1; i >= 0; --i) {
      double sum = d(i);
      for (int k = i + 1; k < iq; ++k) sum -= R(i, k) * r(k);
      r(i) = sum / R(i, i);
    }
  };
  auto free_part_small = [&]() {
    double free_sq = 0.0;
    for (int k = iq; k < N; ++k) free_sq += d(k) * d(k);
    return free_sq <= set.dep_tol * set.dep_tol * d.squaredNorm();
  };

  // Equalities (A's rows, then inequality rows with lb == ub): full steps, never dropped.
  for (int e = 0; e < ME + MI; ++e) {
    if (e >= ME && p.lb(e - ME) != p.ub(e - ME)) continue;
    const int code = -(e + 1);
    Vec n;
    double bound = 0.0;
    normal(code, n, bound);
    directions(n);
    const double resid = n.dot(x) - bound;
    if (free_part_small()) {
      // Dependent on the active equalities: redundant if already met, else contradictory.
      if (std::abs(resid) <= set.feas_tol * (1.0 + std::abs(bound)) * std::max(1.0, n.norm())) continue;
      res.status = QpStatus::kInfeasible;
      res.x = x;
      return res.status;
    }
    const double t2 = -resid / z.dot(n);
    x += t2 * z;
    for (int k = 0; k < iq; ++k) u[static_cast<std::size_t>(k)] -= t2 * r(k);
    u[static_cast<std::size_t>(iq)] = t2;
    act[static_cast<std::size_t>(iq)] = code;
    if (!detail::qp_add<N>(R, J, d, iq, r_norm)) {
      res.status = QpStatus::kInfeasible;
      res.x = x;
      return res.status;
    }
  }
  const int n_eq = iq;

  auto is_active = [&](int code) {
    for (int k = n_eq; k < iq; ++k)
      if (act[static_cast<std::size_t>(k)] == code) return true;
    return false;
  };

  QpStatus status = QpStatus::kOk;
  int iterations = 0;
  for (;;) {
    // Step 1: the most violated inequality side, by distance.
    int ip = -1;
    double worst = 0.0;
    for (int i = 0; i < MI; ++i) {
      if (p.lb(i) == p.ub(i)) continue;
      const double cn = p.C.row(i).norm();
      const double cx = p.C.row(i).dot(x);
      for (int side = 0; side < 2; ++side) {
        const double bound = side == 0 ? p.lb(i) : p.ub(i);
        if (std::isinf(bound)) continue;
        const int code = 2 * i + side;
        if (is_active(code)) continue;
        const double s = side == 0 ? cx - bound : bound - cx;
        const double tol = set.feas_tol * (1.0 + std::abs(bound));
        if (cn == 0.0) {
          if (s < -tol) {
            res.x = x;
            res.status = QpStatus::kInfeasible;
            return res.status;
          }
          continue;
        }
        const double dist = s / cn;
        if (s < -tol && dist < worst) {
          worst = dist;
          ip = code;
        }
      }
    }
    if (ip < 0) break;

    Vec np;
    double bound = 0.0;
    normal(ip, np, bound);
    u[static_cast<std::size_t>(iq)] = 0.0;
    act[static_cast<std::size_t>(iq)] = ip;
    bool added = false;
    while (!added) {
      if (++iterations > set.max_iterations) {
        status = QpStatus::kMaxIterations;
        break;
      }
      directions(np);
      // Partial (dual) step: the first active inequality whose multiplier reaches zero.
      double t1 = kInf;
      int l = -1;
      for (int k = n_eq; k < iq; ++k) {
        if (r(k) > 0.0) {
          const double tk = u[static_cast<std::size_t>(k)] / r(k);
          if (tk < t1) {
            t1 = tk;
            l = k;
          }
        }
      }
      // Full (primal) step: onto the constraint.
      double t2 = kInf;
      if (!free_part_small()) t2 = -(np.dot(x) - bound) / z.dot(np);
      const double t = std::min(t1, t2);
      if (t == kInf) {
        status = QpStatus::kInfeasible;
        break;
      }
      if (t2 == kInf) {
        for (int k = 0; k < iq; ++k) u[static_cast<std::size_t>(k)] -= t * r(k);
        u[static_cast<std::size_t>(iq)] += t;
        detail::qp_drop<N>(R, J, act, u, iq, l);
        continue;
      }
      x += t * z;
      for (int k = 0; k < iq; ++k) u[static_cast<std::size_t>(k)] -= t * r(k);
      u[static_cast<std::size_t>(iq)] += t;
      if (t2 <= t1) {
        if (!detail::qp_add<N>(R, J, d, iq, r_norm)) {
          status = QpStatus::kInfeasible;
          break;
        }
        added = true;
      } else {
        detail::qp_drop<N>(R, J, act, u, iq, l);
      }
    }
    if (status != QpStatus::kOk) break;
  }

  // Multipliers in the documented sign convention (H x + g = sum of u_k n_k here).
  for (int k = 0; k < iq; ++k) {
    const int code = act[static_cast<std::size_t>(k)];
    const double uk = u[static_cast<std::size_t>(k)];
    if (code < 0) {
      const int j = -code - 1;
      if (j >= ME) {
        res.lambda_in(j - ME) = -uk;
      } else if constexpr (ME > 0) {
        res.lambda_eq(j) = -uk;
      }
    } else if (code % 2 == 0) {
      res.lambda_in(code / 2) = -uk;
    } else {
      res.lambda_in(code / 2) = uk;
    }
  }
  res.x = x;
  res.objective = 0.5 * x.dot(p.H * x) + p.g.dot(x);
  res.iterations = iterations;
  res.num_active = iq;
  res.status = status;
  return status;
}

}  // namespace stride::core::dcm
