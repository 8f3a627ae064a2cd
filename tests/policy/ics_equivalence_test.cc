// Proof (b): the ICS equivalence of the paper's Section II-B on a small ICS
// whose full-dimensional DP is tractable.
//
// Two subsystems, like sagittal stance (A) and swing x (B):
//   A: a_{k+1} = a_k + u_A h,  cost qa (a - a_ref)^2 + ra u_A^2 per step,
//   B: b_{k+1} = b_k + u_B h,  cost rb u_B^2 per step,
// and one coupling event at a time the controller chooses (at most T steps
// ahead, the deadline), at a place d: A jumps a -> a - d and then pays
// W(a - d) = p (a - d - c0)^2 (the value after touchdown); B must be at d
// (the touchdown constraint). Controls are whole grid steps, so every state
// stays on the grid and both DPs are exact: "within the grid error" is then
// "equal up to float rounding".
//
// Full DP over (a, b, r) (r = steps left to the deadline) versus the
// augmented subsystems A (a, tau, d) and B (b, tau, d) coordinated by
// minimising V_A + V_B over (tau <= r, d) every step (eq. 19), reading the
// tables through the production GridTable views.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "stride/core/policy/grid.h"
#include "synthetic.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;

constexpr int kN = 41;  // grid points of a, b, d on [-1, 1]
constexpr double kH = 2.0 / (kN - 1);
constexpr int kT = 16;  // deadline (steps)
constexpr int kU = 2;   // |u| <= 2 grid steps per step
constexpr double kQa = 1.0, kRa = 0.02, kRb = 0.05, kP = 3.0, kC0 = 0.2, kARef = 0.3;
constexpr double kBig = 1e4;  // infeasible touchdown (B not at d)

double grid(int i) { return -1.0 + kH * i; }
double W(int ia, int id) {  // value after the event; a - d on the grid of spacing kH
  const double x = grid(ia) - grid(id) - kC0;
  return kP * x * x;
}

struct Problem {
  // Full DP: Vf[r][ia][ib].
  std::vector<double> vf;
  // Augmented: VA[ia][tau][id], UA (control index), VB[ib][tau][id], UB.
  std::vector<float> va, ua, vb, ub;
  std::unique_ptr<stride::test::OwnedTable> ta, tb;
  GridTable<3> ga, gb;

  double& Vf(int r, int ia, int ib) { return vf[(r * kN + ia) * kN + ib]; }
  static std::size_t aug(int i, int tau, int id) {
    return (static_cast<std::size_t>(i) * (kT + 1) + tau) * kN + id;
  }

  Problem() {
    vf.assign((kT + 1) * kN * kN, 0.0);
    for (int ia = 0; ia < kN; ++ia)
      for (int ib = 0; ib < kN; ++ib) Vf(0, ia, ib) = W(ia, ib);  // forced event, d = b
    for (int r = 1; r <= kT; ++r)
      for (int ia = 0; ia < kN; ++ia)
        for (int ib = 0; ib < kN; ++ib) {
          double best = W(ia, ib);  // event now
          for (int ua_ = -kU; ua_ <= kU; ++ua_) {
            const int na = ia + ua_;
            if (na < 0 || na >= kN) continue;
            const double la = kQa * (grid(ia) - kARef) * (grid(ia) - kARef) + kRa * ua_ * ua_;
            for (int ub_ = -kU; ub_ <= kU; ++ub_) {
              const int nb = ib + ub_;
              if (nb < 0 || nb >= kN) continue;
              best = std::min(best, la + kRb * ub_ * ub_ + Vf(r - 1, na, nb));
            }
          }
          Vf(r, ia, ib) = best;
        }
    // Augmented subsystems (tau counts down; the event at tau = 0).
    const std::size_t P = static_cast<std::size_t>(kN) * (kT + 1) * kN;
    va.assign(P, 0.0f);
    ua.assign(P, 0.0f);
    vb.assign(P, 0.0f);
    ub.assign(P, 0.0f);
    std::vector<double> VA(P), VB(P);
    for (int i = 0; i < kN; ++i)
      for (int id = 0; id < kN; ++id) {
        VA[aug(i, 0, id)] = W(i, id);
        VB[aug(i, 0, id)] = i == id ? 0.0 : kBig;
      }
    for (int tau = 1; tau <= kT; ++tau)
      for (int i = 0; i < kN; ++i)
        for (int id = 0; id < kN; ++id) {
          double ba = std::numeric_limits<double>::infinity(), bb = ba;
          int bua = 0, bub = 0;
          for (int u = -kU; u <= kU; ++u) {
            const int n = i + u;
            if (n < 0 || n >= kN) continue;
            const double ca =
                kQa * (grid(i) - kARef) * (grid(i) - kARef) + kRa * u * u + VA[aug(n, tau - 1, id)];
            const double cb = kRb * u * u + VB[aug(n, tau - 1, id)];
            if (ca < ba) {
              ba = ca;
              bua = u;
            }
            if (cb < bb) {
              bb = cb;
              bub = u;
            }
          }
          VA[aug(i, tau, id)] = ba;
          VB[aug(i, tau, id)] = std::min(bb, kBig);
          ua[aug(i, tau, id)] = static_cast<float>(bua);
          ub[aug(i, tau, id)] = static_cast<float>(bub);
        }
    for (std::size_t p = 0; p < P; ++p) {
      va[p] = static_cast<float>(VA[p]);
      vb[p] = static_cast<float>(VB[p]);
    }
    // Core table views over the augmented tables {x, tau_s, d} (tau in seconds, dt = 0.01).
    const tables::Axis ax{-1.0f, 1.0f, kN}, at{0.0f, 0.01f * kT, kT + 1};
    auto view = [&](std::vector<float>& v, std::vector<float>& u, tables::Subsystem id) {
      auto t = std::make_unique<stride::test::OwnedTable>();
      t->view.subsystem = id;
      t->view.rank = 3;
      t->view.num_fields = 2;
      t->view.axes[0] = ax;
      t->view.axes[1] = at;
      t->view.axes[2] = ax;
      t->view.field_data[0] = v.data();
      t->view.field_data[1] = u.data();
      return t;
    };
    ta = view(va, ua, tables::Subsystem::kSagittalDouble);
    tb = view(vb, ub, tables::Subsystem::kSwingX);
    EXPECT_EQ(GridTable<3>::make(ta->view, 2, &ga), Status::kOk);
    EXPECT_EQ(GridTable<3>::make(tb->view, 2, &gb), Status::kOk);
  }

  // The coordinator of the toy ICS: argmin over tau <= r, d of V_A + V_B.
  struct Decision {
    int tau, id;
    float value;
  };
  Decision decide(double a, double b, int r) const {
    Decision best{0, 0, std::numeric_limits<float>::infinity()};
    for (int tau = 0; tau <= r; ++tau)
      for (int id = 0; id < kN; ++id) {
        const float xa[3] = {static_cast<float>(a), 0.01f * tau, static_cast<float>(grid(id))};
        const float xb[3] = {static_cast<float>(b), 0.01f * tau, static_cast<float>(grid(id))};
        const float v = ga.lookup(0, xa) + gb.lookup(0, xb);
        if (v < best.value) best = {tau, id, v};
      }
    return best;
  }
};

TEST(IcsEquivalence, MinimumOfSummedAugmentedValuesEqualsFullDpValue) {
  Problem p;
  double worst = 0.0;
  for (int r = 0; r <= kT; ++r)
    for (int ia = 0; ia < kN; ++ia)
      for (int ib = 0; ib < kN; ++ib) {
        const auto d = p.decide(grid(ia), grid(ib), r);
        const double vf = p.Vf(r, ia, ib);
        worst = std::max(worst, std::fabs(d.value - vf) / (1.0 + vf));
        ASSERT_NEAR(d.value, vf, 1e-5 * (1.0 + vf)) << "r " << r << " a " << grid(ia) << " b " << grid(ib);
      }
  std::printf("eq. 19 over %d states: max |min(V_A+V_B) - V_full| / (1 + V_full) = %.2e\n",
              (kT + 1) * kN * kN, worst);
}

TEST(IcsEquivalence, CoordinatedClosedLoopCostEqualsFullDpOptimum) {
  Problem p;
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> I(0, kN - 1);
  int events_before_deadline = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    int ia = I(rng), ib = I(rng);
    const double v_full = p.Vf(kT, ia, ib);
    double cost = 0.0;
    bool done = false;
    for (int r = kT; r >= 0 && !done; --r) {
      const auto d = p.decide(grid(ia), grid(ib), r);
      if (d.tau == 0) {
        // The event: B must be at d (V_B = 0 only there); A pays W(a - d).
        ASSERT_EQ(d.id, ib) << "touchdown away from the swing foot";
        cost += W(ia, d.id);
        if (r > 0) ++events_before_deadline;
        done = true;
        break;
      }
      // Controls from each subsystem's own policy at the chosen decision.
      const float xa[3] = {static_cast<float>(grid(ia)), 0.01f * d.tau, static_cast<float>(grid(d.id))};
      const float xb[3] = {static_cast<float>(grid(ib)), 0.01f * d.tau, static_cast<float>(grid(d.id))};
      const int uA = static_cast<int>(std::lround(p.ga.lookup(1, xa)));
      const int uB = static_cast<int>(std::lround(p.gb.lookup(1, xb)));
      cost += kQa * (grid(ia) - kARef) * (grid(ia) - kARef) + kRa * uA * uA + kRb * uB * uB;
      ia += uA;
      ib += uB;
      ASSERT_TRUE(ia >= 0 && ia < kN && ib >= 0 && ib < kN);
    }
    ASSERT_TRUE(done);
    worst = std::max(worst, std::fabs(cost - v_full) / (1.0 + v_full));
    EXPECT_NEAR(cost, v_full, 1e-5 * (1.0 + v_full)) << "trial " << trial;
  }
  std::printf(
      "closed loop, 300 starts: max |cost - V_full| / (1 + V_full) = %.2e; %d events chosen before the "
      "deadline\n",
      worst, events_before_deadline);
  // The decision time is a real choice: many runs touch down before they must.
  EXPECT_GT(events_before_deadline, 30);
}

}  // namespace
