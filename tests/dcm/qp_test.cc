// The fixed-size QP solver (core/dcm/qp.h) against an exhaustive active-set
// enumeration on seeded random strictly convex QPs (feasible and not), KKT checks
// of its multipliers, and degenerate / infeasible / invalid cases by hand.
#include "stride/core/dcm/qp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "alloc_guard.h"

namespace {
using namespace stride::core::dcm;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The optimum by enumeration: for every choice of (inactive, lower, upper) per
// inequality row, the minimiser on the equalities plus the chosen rows held as
// equalities (skipped where that KKT matrix is singular); the best primal-feasible
// one is the optimum of a strictly convex QP (its active set contains an
// independent subset that gives the same point). None feasible: infeasible.
template <int N, int ME, int MI>
struct Brute {
  bool feasible = false;
  Eigen::VectorXd x;
  double objective = kInf;
};

template <int N, int ME, int MI>
bool primal_feasible(const QpProblem<N, ME, MI>& p, const Eigen::VectorXd& x, double tol) {
  const Eigen::MatrixXd A = p.A;
  for (int j = 0; j < ME; ++j)
    if (std::abs(A.row(j).dot(x) - p.b(j)) > tol * (1.0 + std::abs(p.b(j)))) return false;
  for (int i = 0; i < MI; ++i) {
    const double cx = p.C.row(i).dot(x);
    if (cx < p.lb(i) - tol * (1.0 + std::abs(p.lb(i)))) return false;
    if (cx > p.ub(i) + tol * (1.0 + std::abs(p.ub(i)))) return false;
  }
  return true;
}

template <int N, int ME, int MI>
Brute<N, ME, MI> brute_force(const QpProblem<N, ME, MI>& p) {
  Brute<N, ME, MI> best;
  int combos = 1;
  for (int i = 0; i < MI; ++i) combos *= 3;
  for (int c = 0; c < combos; ++c) {
    std::vector<Eigen::VectorXd> rows;
    std::vector<double> rhs;
    const Eigen::MatrixXd A = p.A;
    for (int j = 0; j < ME; ++j) {
      rows.push_back(A.row(j).transpose());
      rhs.push_back(p.b(j));
    }
    int code = c;
    bool skip = false;
    for (int i = 0; i < MI; ++i) {
      const int side = code % 3;
      code /= 3;
      if (side == 0) continue;
      const double bound = side == 1 ? p.lb(i) : p.ub(i);
      if (std::isinf(bound)) {
        skip = true;
        break;
      }
      rows.push_back(p.C.row(i).transpose());
      rhs.push_back(bound);
    }
    if (skip) continue;
    const int m = static_cast<int>(rows.size());
    if (m > N) continue;
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + m, N + m);
    Eigen::VectorXd k = Eigen::VectorXd::Zero(N + m);
    K.topLeftCorner(N, N) = p.H;
    k.head(N) = -p.g;
    for (int r = 0; r < m; ++r) {
      K.block(N + r, 0, 1, N) = rows[static_cast<std::size_t>(r)].transpose();
      K.block(0, N + r, N, 1) = rows[static_cast<std::size_t>(r)];
      k(N + r) = rhs[static_cast<std::size_t>(r)];
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
    lu.setThreshold(1e-10);
    if (lu.rank() < N + m) continue;
    const Eigen::VectorXd sol = lu.solve(k);
    const Eigen::VectorXd x = sol.head(N);
    if (!primal_feasible(p, x, 1e-9)) continue;
    const double f = 0.5 * x.dot(p.H * x) + p.g.dot(x);
    if (f < best.objective) {
      best.objective = f;
      best.x = x;
      best.feasible = true;
    }
  }
  return best;
}

// KKT: stationarity, primal feasibility, multiplier signs, complementarity.
template <int N, int ME, int MI>
void expect_kkt(const QpProblem<N, ME, MI>& p, const QpResult<N, ME, MI>& r, double tol) {
  const Eigen::Matrix<double, N, 1> grad =
      p.H * r.x + p.g + p.A.transpose() * r.lambda_eq + p.C.transpose() * r.lambda_in;
  const double scale = 1.0 + p.g.norm() + r.lambda_in.norm() + r.lambda_eq.norm();
  EXPECT_LT(grad.norm(), tol * scale) << "stationarity";
  EXPECT_TRUE(primal_feasible(p, Eigen::VectorXd(r.x), 1e-8));
  for (int i = 0; i < MI; ++i) {
    const double cx = p.C.row(i).dot(r.x);
    const double li = r.lambda_in(i);
    if (p.lb(i) == p.ub(i)) continue;
    if (li > tol) {
      EXPECT_NEAR(cx, p.ub(i), 1e-7 * (1.0 + std::abs(p.ub(i)))) << "upper multiplier off its bound";
    }
    if (li < -tol) {
      EXPECT_NEAR(cx, p.lb(i), 1e-7 * (1.0 + std::abs(p.lb(i)))) << "lower multiplier off its bound";
    }
  }
}

template <int N, int ME, int MI>
QpProblem<N, ME, MI> random_problem(std::mt19937& rng, bool guaranteed_feasible) {
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  QpProblem<N, ME, MI> p;
  Eigen::Matrix<double, N, N> M;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) M(i, j) = nd(rng);
  p.H = M * M.transpose() + 0.1 * Eigen::Matrix<double, N, N>::Identity();
  for (int i = 0; i < N; ++i) p.g(i) = 3.0 * nd(rng);
  Eigen::Matrix<double, N, 1> x0;
  for (int i = 0; i < N; ++i) x0(i) = nd(rng);
  for (int j = 0; j < ME; ++j) {
    double ax = 0.0;
    for (int i = 0; i < N; ++i) {
      p.A(j, i) = nd(rng);
      ax += p.A(j, i) * x0(i);
    }
    p.b(j) = guaranteed_feasible ? ax : nd(rng);
  }
  for (int k = 0; k < MI; ++k) {
    for (int i = 0; i < N; ++i) p.C(k, i) = nd(rng);
    const double c = guaranteed_feasible ? p.C.row(k).dot(x0) : 1.5 * nd(rng);
    p.lb(k) = c - (guaranteed_feasible ? ud(rng) : 0.3 * ud(rng));
    p.ub(k) = c + (guaranteed_feasible ? ud(rng) : 0.3 * ud(rng));
    const double roll = ud(rng);
    if (roll < 0.15) {
      p.lb(k) = -kInf;
    } else if (roll < 0.3) {
      p.ub(k) = kInf;
    }
  }
  return p;
}

struct Tally {
  int feasible = 0, infeasible = 0, with_active = 0;
};

template <int N, int ME, int MI>
Tally run_random(unsigned seed, int count, bool guaranteed_feasible) {
  std::mt19937 rng(seed);
  Tally t;
  for (int n = 0; n < count; ++n) {
    const QpProblem<N, ME, MI> p = random_problem<N, ME, MI>(rng, guaranteed_feasible);
    const Brute<N, ME, MI> bf = brute_force(p);
    QpResult<N, ME, MI> r;
    const QpStatus st = solve_qp(p, r);
    if (bf.feasible) {
      ++t.feasible;
      EXPECT_EQ(st, QpStatus::kOk) << "instance " << n;
      if (st != QpStatus::kOk) continue;
      EXPECT_NEAR(r.objective, bf.objective, 1e-7 * (1.0 + std::abs(bf.objective))) << "instance " << n;
      EXPECT_LT((r.x - bf.x).norm(), 1e-6 * (1.0 + bf.x.norm())) << "instance " << n;
      expect_kkt(p, r, 1e-8);
      if (r.num_active > ME) ++t.with_active;
    } else {
      ++t.infeasible;
      EXPECT_EQ(st, QpStatus::kInfeasible) << "instance " << n;
    }
  }
  std::printf("QP %dx%dx%d seed %u: %d feasible (%d with an active bound), %d infeasible\n", N, ME, MI, seed,
              t.feasible, t.with_active, t.infeasible);
  return t;
}

TEST(DcmQp, RandomFeasibleMatchesEnumeration) {
  Tally t = run_random<4, 1, 5>(1, 400, true);
  EXPECT_EQ(t.feasible, 400);
  EXPECT_GT(t.with_active, 200);  // the bounds bind in most instances
  t = run_random<5, 2, 3>(2, 400, true);
  EXPECT_EQ(t.feasible, 400);
  t = run_random<3, 0, 6>(3, 300, true);
  EXPECT_EQ(t.feasible, 300);
  t = run_random<2, 0, 4>(4, 300, true);
  EXPECT_EQ(t.feasible, 300);
  t = run_random<6, 2, 4>(5, 200, true);
  EXPECT_EQ(t.feasible, 200);
}

TEST(DcmQp, RandomMixedFeasibilityMatchesEnumeration) {
  // Bounds around random centres: a share of the instances has no feasible point.
  Tally t = run_random<3, 1, 4>(6, 400, false);
  EXPECT_GT(t.infeasible, 40);
  EXPECT_GT(t.feasible, 40);
  t = run_random<2, 0, 5>(7, 400, false);
  EXPECT_GT(t.infeasible, 40);
  EXPECT_GT(t.feasible, 10);
  t = run_random<4, 2, 3>(8, 300, false);
  EXPECT_GT(t.infeasible, 20);
}

TEST(DcmQp, UnconstrainedIsClosedForm) {
  std::mt19937 rng(9);
  for (int n = 0; n < 50; ++n) {
    QpProblem<4, 0, 2> p = random_problem<4, 0, 2>(rng, true);
    p.lb.setConstant(-kInf);
    p.ub.setConstant(kInf);
    QpResult<4, 0, 2> r;
    ASSERT_EQ(solve_qp(p, r), QpStatus::kOk);
    const Eigen::Vector4d x = -p.H.ldlt().solve(p.g);
    EXPECT_LT((r.x - x).norm(), 1e-9 * (1.0 + x.norm()));
    EXPECT_EQ(r.num_active, 0);
  }
}

TEST(DcmQp, DegenerateVertex) {
  // Three constraints through the origin in 2-D, the unconstrained minimum at (1, 1):
  // x <= 0, y <= 0, x + y <= 0 are all active at the optimum (0, 0).
  QpProblem<2, 0, 3> p;
  p.g << -1.0, -1.0;
  p.C << 1.0, 0.0, 0.0, 1.0, 1.0, 1.0;
  p.ub << 0.0, 0.0, 0.0;
  QpResult<2, 0, 3> r;
  ASSERT_EQ(solve_qp(p, r), QpStatus::kOk);
  EXPECT_NEAR(r.x(0), 0.0, 1e-12);
  EXPECT_NEAR(r.x(1), 0.0, 1e-12);
  expect_kkt(p, r, 1e-10);
}

TEST(DcmQp, DuplicateRowsAndRedundantEqualities) {
  QpProblem<3, 2, 2> p;
  p.g << -2.0, 0.0, 1.0;
  p.A << 1.0, 1.0, 1.0, 2.0, 2.0, 2.0;  // the same plane twice, consistent
  p.b << 1.0, 2.0;
  p.C << 1.0, 0.0, 0.0, 1.0, 0.0, 0.0;  // the same row twice
  p.ub << 0.5, 0.5;
  QpResult<3, 2, 2> r;
  ASSERT_EQ(solve_qp(p, r), QpStatus::kOk);
  // By hand: x0 = 0.5 on its bound, then x1 + x2 = 0.5 nearest to (0, -1): (0.75, -0.25).
  EXPECT_NEAR(r.x(0), 0.5, 1e-10);
  EXPECT_NEAR(r.x(1), 0.75, 1e-10);
  EXPECT_NEAR(r.x(2), -0.25, 1e-10);
  expect_kkt(p, r, 1e-10);
  // The planes disagree: infeasible.
  p.b << 1.0, 3.0;
  EXPECT_EQ(solve_qp(p, r), QpStatus::kInfeasible);
}

TEST(DcmQp, EqualBoundsActAsEquality) {
  QpProblem<2, 0, 2> p;
  p.g << -1.0, -1.0;
  p.C << 1.0, 0.0, 0.0, 1.0;
  p.lb << 0.25, -kInf;
  p.ub << 0.25, 0.5;
  QpResult<2, 0, 2> r;
  ASSERT_EQ(solve_qp(p, r), QpStatus::kOk);
  EXPECT_NEAR(r.x(0), 0.25, 1e-12);
  EXPECT_NEAR(r.x(1), 0.5, 1e-12);
  expect_kkt(p, r, 1e-10);
}

TEST(DcmQp, InfeasibleCases) {
  {  // x >= 1 and x <= 0 on two rows
    QpProblem<2, 0, 2> p;
    p.C << 1.0, 0.0, 2.0, 0.0;
    p.lb << 1.0, -kInf;
    p.ub << kInf, 0.0;
    QpResult<2, 0, 2> r;
    EXPECT_EQ(solve_qp(p, r), QpStatus::kInfeasible);
  }
  {  // equality outside the box
    QpProblem<2, 1, 1> p;
    p.A << 1.0, 0.0;
    p.b << 2.0;
    p.C << 1.0, 0.0;
    p.ub << 1.0;
    QpResult<2, 1, 1> r;
    EXPECT_EQ(solve_qp(p, r), QpStatus::kInfeasible);
  }
  {  // a zero row with an unmeetable bound; then a meetable one
    QpProblem<2, 0, 1> p;
    p.C << 0.0, 0.0;
    p.lb << 1.0;
    QpResult<2, 0, 1> r;
    EXPECT_EQ(solve_qp(p, r), QpStatus::kInfeasible);
    p.lb << -1.0;
    EXPECT_EQ(solve_qp(p, r), QpStatus::kOk);
  }
}

TEST(DcmQp, InvalidAndNotConvex) {
  QpProblem<2, 0, 1> p;
  p.C << 1.0, 0.0;
  p.lb << 1.0;
  p.ub << 0.0;
  QpResult<2, 0, 1> r;
  EXPECT_EQ(solve_qp(p, r), QpStatus::kInvalid);
  p.lb << 0.0;
  p.ub << 1.0;
  p.g(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_qp(p, r), QpStatus::kInvalid);
  p.g.setZero();
  p.H << 1.0, 0.0, 0.0, -1.0;
  EXPECT_EQ(solve_qp(p, r), QpStatus::kNotConvex);
}

TEST(DcmQp, IterationLimit) {
  QpProblem<2, 0, 2> p;
  p.g << -1.0, -1.0;
  p.C << 1.0, 0.0, 0.0, 1.0;
  p.ub << 0.0, 0.0;
  QpResult<2, 0, 2> r;
  QpSettings s;
  s.max_iterations = 1;
  EXPECT_EQ(solve_qp(p, r, s), QpStatus::kMaxIterations);
  s.max_iterations = 2;
  EXPECT_EQ(solve_qp(p, r, s), QpStatus::kOk);
}

TEST(DcmQp, NoHeap) {
  std::mt19937 rng(10);
  std::vector<QpProblem<5, 2, 3>> ps;
  for (int n = 0; n < 100; ++n) ps.push_back(random_problem<5, 2, 3>(rng, true));
  QpResult<5, 2, 3> r;
  stride::test::AllocGuard guard;
  for (const auto& p : ps) (void)solve_qp(p, r);
  EXPECT_EQ(guard.allocations(), 0u);
}

}  // namespace
