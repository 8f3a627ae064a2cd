// Double-support force distribution (eqs. 36-39): constraints met on seeded
// random feasible cases, impossible cases flagged with a feasible nearest
// answer, the equal-CoP-offset property, zero heap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "alloc_guard.h"
#include "stride/core/lowlevel/force_distribution.h"

namespace {

using namespace stride::core;
using namespace stride::core::lowlevel;

constexpr double kM = 78.0, kG = 9.81;

struct Case {
  Vec3 c, pL, pR, f, n;
};

// A case built from a known feasible distribution, so it must be solvable.
Case feasible_case(std::mt19937_64& rng, const ForceDistributionConfig& cfg) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Case k;
  k.pL = Vec3(0.3 * u(rng), 0.10 + 0.05 * u(rng), 0.0);
  k.pR = Vec3(0.3 * u(rng), -0.10 + 0.05 * u(rng), 0.0);
  const double w = 0.5 + 0.4 * u(rng);
  k.c = w * k.pL + (1 - w) * k.pR + Vec3(0.03 * u(rng), 0.03 * u(rng), 0.95 + 0.05 * u(rng));
  const double fz = kM * kG * (1.0 + 0.3 * u(rng));
  const double zL = w * fz, zR = (1 - w) * fz;
  const double s = 0.8;  // stay inside the limits
  const double mu = cfg.mu / std::sqrt(2.0);
  Vec3 fL(s * mu * zL * u(rng), s * mu * zL * u(rng), zL);
  Vec3 fR(s * mu * zR * u(rng), s * mu * zR * u(rng), zR);
  const double wf = cfg.cop_margin * cfg.foot_half_width_m, lf = cfg.cop_margin * cfg.foot_half_length_m;
  Vec3 tL(s * wf * zL * u(rng), s * lf * zL * u(rng), 0), tR(s * wf * zR * u(rng), s * lf * zR * u(rng), 0);
  k.f = fL + fR;
  k.n = (k.pL - k.c).cross(fL) + tL + (k.pR - k.c).cross(fR) + tR;
  return k;
}

TEST(ForceDistribution, RandomFeasibleCasesMeetConstraintsAndTotals) {
  ForceDistributionConfig cfg;
  std::mt19937_64 rng(36);
  int ok = 0;
  double worst_f = 0, worst_n = 0;
  for (int i = 0; i < 2000; ++i) {
    const Case k = feasible_case(rng, cfg);
    ForceDistribution out;
    const Status s = distribute_forces(cfg, k.f, k.n, k.c, k.pL, k.pR, out);
    EXPECT_EQ(s, Status::kOk) << "case " << i;
    ok += s == Status::kOk;
    for (const FootWrench& w : out.foot) EXPECT_TRUE(wrench_feasible(cfg, w, 1e-9)) << "case " << i;
    worst_f = std::max(worst_f, out.residual_force_N);
    worst_n = std::max(worst_n, out.residual_moment_Nm);
    EXPECT_LE(out.iterations, 60);
  }
  EXPECT_LT(worst_f, 1e-2);
  EXPECT_LT(worst_n, 1e-2);
  std::printf("2000 feasible cases: %d kOk, worst residual force %.2e N, moment %.2e N m\n", ok, worst_f,
              worst_n);
}

TEST(ForceDistribution, RandomDemandsAlwaysReturnFeasibleWrenches) {
  // Arbitrary demands (many impossible): the answer always satisfies (36)-(37);
  // whenever the demand is not met the status says so.
  ForceDistributionConfig cfg;
  std::mt19937_64 rng(37);
  std::normal_distribution<double> n01(0, 1);
  int infeasible = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 pL(0.2 * n01(rng), 0.1, 0), pR(0.2 * n01(rng), -0.1, 0);
    const Vec3 c(0.1 * n01(rng), 0.1 * n01(rng), 0.95);
    const Vec3 f(200 * n01(rng), 200 * n01(rng), 765 + 500 * n01(rng));
    const Vec3 n(100 * n01(rng), 100 * n01(rng), 30 * n01(rng));
    ForceDistribution out;
    const Status s = distribute_forces(cfg, f, n, c, pL, pR, out);
    ASSERT_TRUE(s == Status::kOk || s == Status::kInfeasible);
    for (const FootWrench& w : out.foot) EXPECT_TRUE(wrench_feasible(cfg, w, 1e-9)) << "case " << i;
    if (s == Status::kOk) {
      EXPECT_LT(out.residual_force_N, cfg.infeasible_tol_N);
      EXPECT_LT(out.residual_moment_Nm, cfg.infeasible_tol_N);
    } else {
      ++infeasible;
      EXPECT_TRUE(out.residual_force_N > cfg.infeasible_tol_N ||
                  out.residual_moment_Nm > cfg.infeasible_tol_N);
    }
  }
  EXPECT_GT(infeasible, 100);  // the generator does produce impossible demands
}

// Per-foot limit scale (a held foot with no sensed load): that foot's shear
// and torques stay within the scaled limits on arbitrary demands.
TEST(ForceDistribution, ScaledFootLimitsHold) {
  ForceDistributionConfig cfg;
  ForceDistributionConfig scaled = cfg;
  const double k = 0.1;
  scaled.mu *= k;
  scaled.foot_half_width_m *= k;
  scaled.foot_half_length_m *= k;
  std::mt19937_64 rng(39);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 pL(0.2 * n01(rng), 0.1, 0), pR(0.2 * n01(rng), -0.1, 0);
    const Vec3 c(0.1 * n01(rng), 0.1 * n01(rng), 0.95);
    const Vec3 f(100 * n01(rng), 100 * n01(rng), 765 + 200 * n01(rng));
    const Vec3 n(50 * n01(rng), 50 * n01(rng), 10 * n01(rng));
    const std::size_t held = static_cast<std::size_t>(i % 2);
    std::array<double, 2> scale = {1.0, 1.0};
    scale[held] = k;
    ForceDistribution out;
    const Status s = distribute_forces(cfg, f, n, c, pL, pR, out, scale);
    ASSERT_TRUE(s == Status::kOk || s == Status::kInfeasible);
    EXPECT_TRUE(wrench_feasible(scaled, out.foot[held], 1e-9)) << "case " << i;
    EXPECT_TRUE(wrench_feasible(cfg, out.foot[1 - held], 1e-9)) << "case " << i;
  }
  // Out-of-range scales are taken as 1.
  ForceDistribution a, b;
  const Vec3 pL(0, 0.1, 0), pR(0, -0.1, 0), c(0, 0.05, 0.95);
  ASSERT_EQ(distribute_forces(cfg, Vec3(0, 50, kM * kG), Vec3(20, 0, 0), c, pL, pR, a), Status::kOk);
  ASSERT_EQ(distribute_forces(cfg, Vec3(0, 50, kM * kG), Vec3(20, 0, 0), c, pL, pR, b, {NAN, 2.0}),
            Status::kOk);
  EXPECT_NEAR((a.foot[0].f_W_N - b.foot[0].f_W_N).norm(), 0.0, 1e-12);
}

// Torque caps of a known load (a rigid sole's sensed load): each foot's
// torques stay within the CoP limits of that load on arbitrary demands; a
// coronal moment one sole cannot carry moves load to the other foot; no cap
// (+inf, NaN) is the uncapped answer.
TEST(ForceDistribution, SensedLoadCapsTheFootTorques) {
  ForceDistributionConfig cfg;
  std::mt19937_64 rng(41);
  std::normal_distribution<double> n01(0, 1);
  std::uniform_real_distribution<double> u01(0, 1);
  const double wf = cfg.cop_margin * cfg.foot_half_width_m, lf = cfg.cop_margin * cfg.foot_half_length_m;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 pL(0.2 * n01(rng), 0.1, 0), pR(0.2 * n01(rng), -0.1, 0);
    const Vec3 c(0.1 * n01(rng), 0.1 * n01(rng), 0.95);
    const Vec3 f(100 * n01(rng), 100 * n01(rng), 765 + 200 * n01(rng));
    const Vec3 n(50 * n01(rng), 50 * n01(rng), 10 * n01(rng));
    const std::array<double, 2> load = {800.0 * u01(rng), 800.0 * u01(rng)};
    ForceDistribution out;
    const Status s = distribute_forces(cfg, f, n, c, pL, pR, out, {1.0, 1.0}, load);
    ASSERT_TRUE(s == Status::kOk || s == Status::kInfeasible);
    for (std::size_t l = 0; l < 2; ++l) {
      const double L = std::max(load[l], 1.0);
      EXPECT_TRUE(wrench_feasible(cfg, out.foot[l], 1e-9)) << "case " << i;
      EXPECT_LE(std::abs(out.foot[l].tau_x_Nm), wf * L * (1 + 1e-9)) << "case " << i;
      EXPECT_LE(std::abs(out.foot[l].tau_y_Nm), lf * L * (1 + 1e-9)) << "case " << i;
    }
  }
  // Standing, a pitch moment (feet side by side: only the soles can carry
  // it): uncapped, each sole takes half; with the left sole's load capped at
  // 100 N, the right sole takes what the left cannot and the total is met.
  const Vec3 pL(0, 0.1, 0), pR(0, -0.1, 0), c(0, 0, 0.95);
  const Vec3 f(0, 0, kM * kG), n(0, 40, 0);
  ForceDistribution free, capped, none;
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, free), Status::kOk);
  EXPECT_NEAR(free.foot[0].tau_y_Nm, 20.0, 0.5);
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, capped, {1.0, 1.0}, {100.0, 1e4}), Status::kOk);
  EXPECT_LE(std::abs(capped.foot[0].tau_y_Nm), lf * 100.0 + 1e-9);
  EXPECT_GT(capped.foot[1].tau_y_Nm, 40.0 - lf * 100.0 - 1e-2);
  EXPECT_NEAR(capped.n_total_com_W_Nm.y(), 40.0, 1e-2);
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, none, {1.0, 1.0}, {INFINITY, NAN}), Status::kOk);
  for (std::size_t l = 0; l < 2; ++l) {
    EXPECT_NEAR((free.foot[l].f_W_N - none.foot[l].f_W_N).norm(), 0.0, 1e-12);
    EXPECT_NEAR(free.foot[l].tau_x_Nm - none.foot[l].tau_x_Nm, 0.0, 1e-12);
  }
}

// Drive ratings: on seeded random demands with random drive maps (a shank
// pitched and rolled over the foot) and yaw offsets, each foot's drive torques
// stay within their limits (offsets within half the limit); feet side by side
// with the left pitch drive rated 10 N m, the right foot carries the rest of a
// pitch moment; infinite limits are the unbounded answer.
TEST(ForceDistribution, DriveRatingsBoundTheFootTorques) {
  ForceDistributionConfig cfg;
  std::mt19937_64 rng(47);
  std::normal_distribution<double> n01(0, 1);
  int bound_active = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 pL(0.2 * n01(rng), 0.1, 0), pR(0.2 * n01(rng), -0.1, 0);
    const Vec3 c(0.1 * n01(rng), 0.1 * n01(rng), 0.95);
    const Vec3 f(100 * n01(rng), 100 * n01(rng), 765 + 200 * n01(rng));
    const Vec3 n(50 * n01(rng), 50 * n01(rng), 10 * n01(rng));
    std::array<AnkleDriveMap, 2> drives{};
    for (AnkleDriveMap& m : drives) {
      const double th = 0.5 * n01(rng), ph = 0.3 * n01(rng);
      m.M << 1.0 / std::cos(th), std::tan(ph), 0.1 * n01(rng), 1.0 / std::cos(ph);
      m.offset_Nm = {5.0 * n01(rng), 5.0 * n01(rng)};
      m.limit_Nm = {10.0 + 10.0 * std::abs(n01(rng)), 15.0 + 15.0 * std::abs(n01(rng))};
    }
    ForceDistribution free, out;
    ASSERT_NE(distribute_forces(cfg, f, n, c, pL, pR, free), Status::kNonFinite);
    const Status s = distribute_forces(cfg, f, n, c, pL, pR, out, {1.0, 1.0}, {INFINITY, INFINITY}, &drives);
    ASSERT_TRUE(s == Status::kOk || s == Status::kInfeasible);
    for (std::size_t l = 0; l < 2; ++l) {
      const AnkleDriveMap& m = drives[l];
      EXPECT_TRUE(wrench_feasible(cfg, out.foot[l], 1e-9)) << "case " << i;
      const Eigen::Vector2d t(out.foot[l].tau_x_Nm, out.foot[l].tau_y_Nm);
      const Eigen::Vector2d tf(free.foot[l].tau_x_Nm, free.foot[l].tau_y_Nm);
      for (int k = 0; k < 2; ++k) {
        const double off = std::clamp(m.offset_Nm(k), -0.5 * m.limit_Nm(k), 0.5 * m.limit_Nm(k));
        EXPECT_LE(std::abs(m.M.row(k).dot(t) + off), m.limit_Nm(k) * (1 + 1e-9)) << "case " << i;
        bound_active += std::abs(m.M.row(k).dot(tf) + off) > m.limit_Nm(k);
      }
    }
  }
  EXPECT_GT(bound_active, 100);  // the limits bind in many of the cases
  const Vec3 pL(0, 0.1, 0), pR(0, -0.1, 0), c(0, 0, 0.95);
  const Vec3 f(0, 0, kM * kG), n(0, 40, 0);
  std::array<AnkleDriveMap, 2> drives{};
  drives[0].limit_Nm = {INFINITY, 10.0};
  ForceDistribution bounded, unbounded;
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, bounded, {1.0, 1.0}, {INFINITY, INFINITY}, &drives),
            Status::kOk);
  EXPECT_LE(std::abs(bounded.foot[0].tau_y_Nm), 10.0 + 1e-9);
  EXPECT_GT(bounded.foot[1].tau_y_Nm, 30.0 - 1e-2);
  EXPECT_NEAR(bounded.n_total_com_W_Nm.y(), 40.0, 1e-2);
  const std::array<AnkleDriveMap, 2> none{};
  ForceDistribution free;
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, free), Status::kOk);
  ASSERT_EQ(distribute_forces(cfg, f, n, c, pL, pR, unbounded, {1.0, 1.0}, {INFINITY, INFINITY}, &none),
            Status::kOk);
  for (std::size_t l = 0; l < 2; ++l) {
    EXPECT_NEAR((free.foot[l].f_W_N - unbounded.foot[l].f_W_N).norm(), 0.0, 1e-12);
    EXPECT_NEAR(free.foot[l].tau_y_Nm - unbounded.foot[l].tau_y_Nm, 0.0, 1e-12);
  }
  // A wrench scaled into the limits: toward zero, onto the binding one.
  FootWrench w;
  w.tau_x_Nm = 40.0;
  w.tau_y_Nm = 20.0;
  AnkleDriveMap m;
  m.limit_Nm = {20.0, 100.0};
  EXPECT_TRUE(scale_to_drive_limits(m, w));
  EXPECT_NEAR(w.tau_x_Nm, 20.0, 1e-12);
  EXPECT_NEAR(w.tau_y_Nm, 10.0, 1e-12);
  EXPECT_FALSE(scale_to_drive_limits(m, w));
}

TEST(ForceDistribution, ImpossibleDemandsAreFlagged) {
  ForceDistributionConfig cfg;
  const Vec3 pL(0, 0.1, 0), pR(0, -0.1, 0), c(0, 0, 0.95);
  ForceDistribution out;
  // Pulling on the ground.
  EXPECT_EQ(distribute_forces(cfg, Vec3(0, 0, -100), Vec3::Zero(), c, pL, pR, out), Status::kInfeasible);
  for (const FootWrench& w : out.foot) EXPECT_TRUE(wrench_feasible(cfg, w));
  // Shear beyond friction.
  EXPECT_EQ(distribute_forces(cfg, Vec3(600, 0, 765), Vec3::Zero(), c, pL, pR, out), Status::kInfeasible);
  for (const FootWrench& w : out.foot) EXPECT_TRUE(wrench_feasible(cfg, w));
  // Pitch moment beyond what the feet's length allows (CoP off the feet).
  EXPECT_EQ(distribute_forces(cfg, Vec3(0, 0, 765), Vec3(0, 300, 0), c, pL, pR, out), Status::kInfeasible);
  for (const FootWrench& w : out.foot) EXPECT_TRUE(wrench_feasible(cfg, w));
  // The nearest feasible answer saturates the CoP in the asked direction.
  EXPECT_GT(out.foot[0].tau_y_Nm + out.foot[1].tau_y_Nm, 0.9 * cfg.cop_margin * cfg.foot_half_length_m * 765);
  // Non-finite input.
  EXPECT_EQ(distribute_forces(cfg, Vec3(0, 0, NAN), Vec3::Zero(), c, pL, pR, out), Status::kNonFinite);
}

TEST(ForceDistribution, StandingSplitsEvenlyAndCopOffsetsMatch) {
  ForceDistributionConfig cfg;
  const Vec3 pL(0, 0.1, 0), pR(0, -0.1, 0), c(0, 0, 0.95);
  ForceDistribution out;
  ASSERT_EQ(distribute_forces(cfg, Vec3(0, 0, kM * kG), Vec3::Zero(), c, pL, pR, out), Status::kOk);
  EXPECT_NEAR(out.foot[0].f_W_N.z(), kM * kG / 2, 1e-3);
  EXPECT_NEAR(out.foot[1].f_W_N.z(), kM * kG / 2, 1e-3);
  // A forward pitch moment with the CoM off-centre: equal CoP offsets (eq. 39's property).
  const Vec3 c2(0.0, 0.04, 0.95);
  ASSERT_EQ(distribute_forces(cfg, Vec3(10, 0, kM * kG), Vec3(0, 30, 0), c2, pL, pR, out), Status::kOk);
  const double copL = out.foot[0].tau_y_Nm / out.foot[0].f_W_N.z();
  const double copR = out.foot[1].tau_y_Nm / out.foot[1].f_W_N.z();
  EXPECT_NEAR(copL, copR, 2e-3);
  EXPECT_NEAR(out.foot[0].f_W_N.x() / out.foot[0].f_W_N.z(), out.foot[1].f_W_N.x() / out.foot[1].f_W_N.z(),
              2e-3);
}

TEST(ForceDistribution, NoHeap) {
  ForceDistributionConfig cfg;
  std::mt19937_64 rng(38);
  std::vector<Case> cases;
  for (int i = 0; i < 200; ++i) cases.push_back(feasible_case(rng, cfg));
  ForceDistribution out;
  stride::test::AllocGuard guard;
  int ok = 0;
  for (const Case& k : cases) ok += distribute_forces(cfg, k.f, k.n, k.c, k.pL, k.pR, out) == Status::kOk;
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(ok, 200);
}

}  // namespace
