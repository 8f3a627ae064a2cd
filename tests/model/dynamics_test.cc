// Self-consistency of the core dynamics without Simbody: Jacobians against
// finite differences of the kinematics, Jdot*u against finite differences of
// J u, M symmetric positive definite, the standing configuration, zero heap.
#include <gtest/gtest.h>

#include <random>

#include "alloc_guard.h"
#include "stride/core/model/dynamics.h"

namespace {

using namespace stride::core::model;

VecQ standing_q() {
  VecQ q = VecQ::Zero();
  q[kQTorsoQuatW] = 1.0;
  q[kQTorsoPos + 2] = kThighLength_m + kShankLength_m;
  return q;
}

// Advance q along u for dt (quaternion integrated exactly for the torso).
VecQ integrate(const VecQ& q, const VecU& u, double dt) {
  VecQ r = q;
  const Vec3 w = u.segment<3>(kUTorsoAngVel);
  Eigen::Quaterniond qq(q[0], q[1], q[2], q[3]);
  const double wn = w.norm();
  Eigen::Quaterniond dq =
      wn > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(wn * dt, w / wn)) : Eigen::Quaterniond::Identity();
  qq = dq * qq;  // omega is in Ground
  r[0] = qq.w();
  r[1] = qq.x();
  r[2] = qq.y();
  r[3] = qq.z();
  r.segment<3>(kQTorsoPos) += dt * u.segment<3>(kUTorsoLinVel);
  for (int i = kUFirstJoint; i < kNu; ++i) r[i + 1] += dt * u[i];
  return r;
}

TEST(Dynamics, StandingGeometry) {
  Model model;
  Data d;
  forward_kinematics(model, standing_q(), VecU::Zero(), d);
  EXPECT_NEAR(d.p_W_foot_m[0].z(), 0.0, 1e-15);
  EXPECT_NEAR(d.p_W_foot_m[0].y(), kHipHalfWidth_m, 1e-15);
  EXPECT_NEAR(d.p_W_foot_m[1].y(), -kHipHalfWidth_m, 1e-15);
  // Standing straight: CoM 1.00 +/- 0.02 m (DESIGN.md section 6).
  EXPECT_NEAR(d.com_W_m.z(), 1.0, 0.02);
  bias_forces(model, d);
  // At rest the bias is gravity: the torso's vertical force is m g.
  EXPECT_NEAR(d.h[kUTorsoLinVel + 2], kTotalMass_kg * 9.81, 1e-9);
}

TEST(Dynamics, JacobiansMatchFiniteDifferences) {
  Model model;
  Data d, dp, dm;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0, 1);
  for (int n = 0; n < 50; ++n) {
    VecQ q = standing_q();
    for (int i = 7; i < kNq; ++i) q[i] = 0.8 * n01(rng);
    Eigen::Quaterniond qq(Eigen::AngleAxisd(0.5 * n01(rng), Vec3(n01(rng), n01(rng), n01(rng)).normalized()));
    q[0] = qq.w();
    q[1] = qq.x();
    q[2] = qq.y();
    q[3] = qq.z();
    VecU u;
    for (int i = 0; i < kNu; ++i) u[i] = n01(rng);
    const double h = 1e-6;
    forward_kinematics(model, q, u, d);
    forward_kinematics(model, integrate(q, u, h), u, dp);
    forward_kinematics(model, integrate(q, u, -h), u, dm);
    for (int s = 0; s < 2; ++s) {
      const Vec3 v_fd = (dp.p_W_foot_m[s] - dm.p_W_foot_m[s]) / (2 * h);
      EXPECT_LT((v_fd - d.J_foot[s] * u).norm(), 1e-6);
      const Vec3 a_fd = (dp.J_foot[s] * u - dm.J_foot[s] * u) / (2 * h);
      EXPECT_LT((a_fd - d.Jdotu_foot_mps2[s]).norm(), 1e-5);
    }
    const Vec3 vc_fd = (dp.com_W_m - dm.com_W_m) / (2 * h);
    EXPECT_LT((vc_fd - d.comdot_W_mps).norm(), 1e-6);
    const Vec3 ac_fd = (dp.J_com * u - dm.J_com * u) / (2 * h);
    EXPECT_LT((ac_fd - d.Jdotu_com_mps2).norm(), 1e-5);
  }
}

TEST(Dynamics, MassMatrixSymmetricPositiveDefiniteAndEnergy) {
  Model model;
  Data d;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0, 1);
  for (int n = 0; n < 100; ++n) {
    VecQ q = standing_q();
    for (int i = 7; i < kNq; ++i) q[i] = n01(rng);
    VecU u;
    for (int i = 0; i < kNu; ++i) u[i] = n01(rng);
    forward_kinematics(model, q, u, d);
    mass_matrix(model, d);
    EXPECT_LT((d.M - d.M.transpose()).norm(), 1e-12);
    Eigen::LLT<MatUU> llt(d.M);
    EXPECT_EQ(llt.info(), Eigen::Success);
    // Kinetic energy 1/2 u^T M u equals the sum over bodies.
    double T = 0;
    for (int b = 0; b < kNumBodies; ++b) {
      const Vec3 w = d.V_WB[b].head<3>();
      const Vec3 vc = d.V_WB[b].tail<3>() + w.cross(d.c_WB_m[b]);
      const Mat3 I = d.R_WB[b] * model.body[b].inertia_B_kgm2 * d.R_WB[b].transpose();
      T += 0.5 * model.body[b].mass_kg * vc.squaredNorm() + 0.5 * w.dot(I * w);
    }
    EXPECT_NEAR(0.5 * u.dot(d.M * u), T, 1e-9 * std::max(1.0, T));
  }
}

// feet_kinematics computes the feet by the same operations as forward_kinematics:
// equal bit for bit over random states (the estimator's first pass relies on it).
TEST(Dynamics, FeetKinematicsEqualsTheFullPassBitForBit) {
  Model model;
  Data full, feet;
  std::mt19937_64 rng(13);
  std::normal_distribution<double> n01(0, 1);
  for (int n = 0; n < 200; ++n) {
    VecQ q = standing_q();
    Eigen::Quaterniond qq(1.0 + 0.1 * n01(rng), 0.1 * n01(rng), 0.1 * n01(rng),
                          0.1 * n01(rng));  // normalized inside
    q[0] = qq.w();
    q[1] = qq.x();
    q[2] = qq.y();
    q[3] = qq.z();
    for (int i = 0; i < 3; ++i) q[kQTorsoPos + i] = n01(rng);
    for (int i = kUFirstJoint; i < kNu; ++i) q[i + 1] = 0.5 * n01(rng);
    VecU u;
    for (int i = 0; i < kNu; ++i) u[i] = n01(rng);
    forward_kinematics(model, q, u, full);
    feet_kinematics(model, q, u, feet);
    for (int l = 0; l < kNumLegs; ++l) {
      const auto li = static_cast<std::size_t>(l);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(feet.p_W_foot_m[li][k], full.p_W_foot_m[li][k]) << n;
        EXPECT_EQ(feet.v_W_foot_mps[li][k], full.v_W_foot_mps[li][k]) << n;
      }
    }
  }
}

TEST(Dynamics, NoHeap) {
  Model model;
  Data d;
  VecQ q = standing_q();
  VecU u = VecU::Constant(0.3);
  stride::test::AllocGuard guard;
  for (int i = 0; i < 1000; ++i) {
    q[kQLeftKnee] = 0.001 * i;
    feet_kinematics(model, q, u, d);
    forward_kinematics(model, q, u, d);
    mass_matrix(model, d);
    bias_forces(model, d);
  }
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(stride::test::alloc_hooks_active());
}

}  // namespace
