// Exact discrete-time LQ solutions used as ground truth and as the analytic
// swing controller near touchdown.
#include "stride/dp/lq.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

#include "stride/dp/solver.h"

namespace stride::dp::lq {

double swing_cost_to_go(double e0, double v0, int k, double dt, double gamma, double w_acc, double w_pos,
                        double ref, double w_td_vel, double* a0) {
  if (k < 1) throw std::invalid_argument("swing_cost_to_go: k >= 1");
  // e_j = alpha_j + G_j . a with G_j[i] = dt^2 (j - i - 1/2) for i < j.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(k, k);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(k);
  double c0 = 0.0, gj = 1.0;
  Eigen::VectorXd G(k);
  for (int j = 0; j < k; ++j, gj *= gamma) {
    H(j, j) += gj * dt * w_acc;
    if (w_pos != 0.0) {
      G.setZero();
      for (int i = 0; i < j; ++i) G[i] = dt * dt * (j - i - 0.5);
      const double alpha = e0 + v0 * j * dt - ref;
      H += gj * dt * w_pos * G * G.transpose();
      f += gj * dt * w_pos * alpha * G;
      c0 += gj * dt * w_pos * alpha * alpha;
    }
  }
  if (w_td_vel != 0.0) {
    // Touchdown velocity v_k = v0 + dt sum a: gamma^k w_td_vel v_k^2 at t_td = 0.
    const double wk = std::pow(gamma, k) * w_td_vel;
    H += wk * dt * dt * Eigen::MatrixXd::Ones(k, k);
    f += Eigen::VectorXd::Constant(k, wk * dt * v0);
    c0 += wk * v0 * v0;
  }
  Eigen::VectorXd g(k);
  for (int i = 0; i < k; ++i) g[i] = dt * dt * (k - i - 0.5);
  const double alpha_k = e0 + v0 * k * dt;
  Eigen::MatrixXd KKT = Eigen::MatrixXd::Zero(k + 1, k + 1);
  KKT.topLeftCorner(k, k) = 2.0 * H;
  KKT.block(0, k, k, 1) = g;
  KKT.block(k, 0, 1, k) = g.transpose();
  Eigen::VectorXd rhs(k + 1);
  rhs.head(k) = -2.0 * f;
  rhs[k] = -alpha_k;
  const Eigen::VectorXd sol = KKT.partialPivLu().solve(rhs);
  const Eigen::VectorXd a = sol.head(k);
  if (a0) *a0 = a[0];
  return a.dot(H * a) + 2.0 * f.dot(a) + c0;
}

double swing_min_energy(double e0, double v0, int k, double dt, double gamma, double w_acc) {
  const double T = k * dt, d = e0 + v0 * T;
  double S = 0.0, gi = 1.0;
  for (int j = 0; j < k; ++j, gi /= gamma) {
    const double r = T - (j + 0.5) * dt;
    S += gi * r * r;
  }
  return w_acc * d * d / (dt * S);
}

namespace {

// Exact ZOH discretisation of cddot = wsq c + b u.
void lipm_ab(double wsq, double b, double dt, Eigen::Matrix2d* A, Eigen::Vector2d* B) {
  double c, cd;
  lipm_step(wsq, b, dt, 1.0, 0.0, 0.0, &c, &cd);
  (*A)(0, 0) = c;
  (*A)(1, 0) = cd;
  lipm_step(wsq, b, dt, 0.0, 1.0, 0.0, &c, &cd);
  (*A)(0, 1) = c;
  (*A)(1, 1) = cd;
  lipm_step(wsq, b, dt, 0.0, 0.0, 1.0, &c, &cd);
  (*B)[0] = c;
  (*B)[1] = cd;
}

template <int N>
Eigen::Matrix<double, N, N> riccati_step(const Eigen::Matrix<double, N, N>& P,
                                         const Eigen::Matrix<double, N, N>& A,
                                         const Eigen::Matrix<double, N, 1>& B,
                                         const Eigen::Matrix<double, N, N>& Q, double R, double gamma) {
  const Eigen::Matrix<double, N, 1> PB = P * B;
  const double s = R + gamma * B.dot(PB);
  const Eigen::Matrix<double, 1, N> K = gamma * (PB.transpose() * A) / s;
  Eigen::Matrix<double, N, N> Pn = Q + gamma * A.transpose() * P * A - s * K.transpose() * K;
  return 0.5 * (Pn + Pn.transpose());
}

}  // namespace

double stand_value(const StandSpec& s, double c, double cd) {
  const double dt = s.num.dt_s, gamma = s.model.discount(dt);
  Eigen::Matrix2d A, Q = Eigen::Matrix2d::Zero(), P = Eigen::Matrix2d::Zero();
  Eigen::Vector2d B;
  lipm_ab(s.model.omega_sq(), 1.0 / (s.model.mass_kg * s.model.lipm_height_m), dt, &A, &B);
  Q(0, 0) = dt * s.w_pos;
  Q(1, 1) = dt * s.w_vel;
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Matrix2d Pn = riccati_step<2>(P, A, B, Q, dt * s.w_tau, gamma);
    const double d = (Pn - P).cwiseAbs().maxCoeff();
    P = Pn;
    if (d < 1e-13 * (1.0 + P.cwiseAbs().maxCoeff())) break;
  }
  const Eigen::Vector2d x(c, cd);
  return x.dot(P * x);
}

StanceLq::StanceLq(const StanceSpec& s, double vref, int cycles) {
  const double dt = s.num.dt_s, gamma = s.model.discount(dt);
  const double m = s.model.mass_kg, h = s.model.lipm_height_m;
  n_ss_ = s.t_td_s.n;
  n_ds_ = s.t_t_s.n;
  const int nom_ds = static_cast<int>(std::lround(s.nominal_ds_s / dt));
  const int nom_ss = static_cast<int>(std::lround(s.nominal_ss_s / dt));
  const double mir = s.plane == StanceSpec::Plane::kCoronal ? -1.0 : 1.0;
  Eigen::Matrix2d A2s, A2d;
  Eigen::Vector2d B2s, B2d;
  lipm_ab(s.model.omega_sq(), 1.0 / (m * h), dt, &A2s, &B2s);
  lipm_ab(0.0, 1.0 / (m * h), dt, &A2d, &B2d);
  // Single support z = (c, cd, p, 1); double support z = (c, cd, 1).
  Eigen::Matrix4d As = Eigen::Matrix4d::Identity(), Qs = Eigen::Matrix4d::Zero();
  As.topLeftCorner<2, 2>() = A2s;
  Eigen::Vector4d Bs(B2s[0], B2s[1], 0, 0);
  Eigen::Matrix3d Ad = Eigen::Matrix3d::Identity(), Qd = Eigen::Matrix3d::Zero();
  Ad.topLeftCorner<2, 2>() = A2d;
  Eigen::Vector3d Bd(B2d[0], B2d[1], 0);
  {
    Eigen::Vector4d ep(1, 0, 0, -s.pos_ref_m), ev(0, 1, 0, -vref);
    Qs = dt * (s.w_pos * ep * ep.transpose() + s.w_vel * ev * ev.transpose());
    Eigen::Vector3d dp(1, 0, -s.pos_ref_m), dv(0, 1, -vref);
    Qd = dt * (s.w_pos * dp * dp.transpose() + s.w_vel * dv * dv.transpose());
  }
  const double R = dt * s.w_tau;
  std::vector<Eigen::Matrix4d> Ps(n_ss_, Eigen::Matrix4d::Zero());
  std::vector<Eigen::Matrix3d> Pd(n_ds_, Eigen::Matrix3d::Zero());
  Eigen::Matrix<double, 3, 4> M = Eigen::Matrix<double, 3, 4>::Zero();  // touchdown map
  M(0, 0) = mir;
  M(0, 2) = -mir;
  M(1, 1) = mir;
  M(2, 3) = 1.0;
  for (int cyc = 0; cyc < cycles; ++cyc) {
    Ps[0] = M.transpose() * Pd[nom_ds] * M;
    for (int t = 1; t < n_ss_; ++t) Ps[t] = riccati_step<4>(Ps[t - 1], As, Bs, Qs, R, gamma);
    // Lift-off: minimise over p (index 2) of Ps[nom_ss].
    const Eigen::Matrix4d& P = Ps[nom_ss];
    const int r[3] = {0, 1, 3};
    if (P(2, 2) < -1e-12) throw std::runtime_error("StanceLq: value not convex in p_td");
    const bool depends_on_p = P(2, 2) > 1e-12;  // not in the first cycle (zero start)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        Pd[0](i, j) = P(r[i], r[j]) - (depends_on_p ? P(r[i], 2) * P(2, r[j]) / P(2, 2) : 0.0);
    for (int t = 1; t < n_ds_; ++t) Pd[t] = riccati_step<3>(Pd[t - 1], Ad, Bd, Qd, R, gamma);
  }
  ss_.resize(16 * n_ss_);
  ds_.resize(9 * n_ds_);
  for (int t = 0; t < n_ss_; ++t) {
    Eigen::Map<Eigen::Matrix4d> dst(&ss_[16 * t]);
    dst = Ps[t];
  }
  for (int t = 0; t < n_ds_; ++t) {
    Eigen::Map<Eigen::Matrix3d> dst(&ds_[9 * t]);
    dst = Pd[t];
  }
}

double StanceLq::single(double c, double cd, int t, double p) const {
  const Eigen::Map<const Eigen::Matrix4d> P(&ss_.at(16 * t));
  const Eigen::Vector4d z(c, cd, p, 1.0);
  return z.dot(P * z);
}

double StanceLq::dbl(double c, double cd, int t) const {
  const Eigen::Map<const Eigen::Matrix3d> P(&ds_.at(9 * t));
  const Eigen::Vector3d z(c, cd, 1.0);
  return z.dot(P * z);
}

}  // namespace stride::dp::lq
