// The standing-balance controller from two 2-D policies: LIPM accelerations
// from the policies' torques, per axis, no mirror; a stabilising policy table
// brings a pushed CoM back; bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_guard.h"
#include "stride/core/policy/standing.h"
#include "synthetic.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;

constexpr double kM = 78.0, kH = 0.95, kW2 = 9.81 / 0.95;

// Pole placement for cddot = w2 c + tau/(m h): tau = -m h ((w2 + k1) c + k2 cdot)
// gives cddot = -k1 c - k2 cdot (poles at -3, -3: k1 = 9, k2 = 6); value x'Px with
// P of the closed loop (any positive form serves as a value here).
std::unique_ptr<stride::test::OwnedTable> stand_table(tables::Subsystem id, float gain_scale) {
  const tables::Axis ac{-0.3f, 0.3f, 61}, av{-1.5f, 1.5f, 61};
  return stride::test::make_table(id, {ac, av}, 2, [=](const float* x, float* o) {
    const double c = x[0], v = x[1];
    o[0] = static_cast<float>(10 * c * c + 2 * c * v + v * v);
    o[1] = static_cast<float>(-gain_scale * kM * kH * ((kW2 + 9.0) * c + 6.0 * v));
  });
}

TEST(Standing, AccelerationsFromThePoliciesAndRecoveryFromAPush) {
  auto tx = stand_table(tables::Subsystem::kStandX, 1.0f);
  auto ty = stand_table(tables::Subsystem::kStandY, 0.8f);
  StandingController sc;
  ASSERT_EQ(StandingController::build(tx->view, ty->view, StandingConfig{}, &sc), Status::kOk);
  StandingInputs in;
  in.cdot_mps[0] = 0.4;   // a forward push
  in.cdot_mps[1] = -0.2;  // and a little to the right
  StandingOutputs out;
  const double dt = 0.0025;
  stride::test::AllocGuard guard;
  for (int k = 0; k < 1600; ++k) {  // 4 s
    ASSERT_EQ(sc.step(in, out), Status::kOk);
    for (int a = 0; a < 2; ++a) {
      const double tau = a == 0 ? out.tau_y_Nm : out.tau_x_Nm;
      ASSERT_NEAR(out.cddot_des_mps2[a], kW2 * in.c_m[a] + tau / (kM * kH), 1e-6);
      in.c_m[a] += dt * in.cdot_mps[a] + 0.5 * dt * dt * out.cddot_des_mps2[a];
      in.cdot_mps[a] += dt * out.cddot_des_mps2[a];
    }
  }
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_NEAR(in.c_m[0], 0.0, 2e-3);
  EXPECT_NEAR(in.c_m[1], 0.0, 2e-3);
  EXPECT_NEAR(in.cdot_mps[0], 0.0, 2e-3);
  // The y policy differs from x: each axis reads its own table.
  in = StandingInputs{};
  in.c_m[0] = in.c_m[1] = 0.05;
  ASSERT_EQ(sc.step(in, out), Status::kOk);
  EXPECT_NEAR(out.tau_x_Nm, 0.8 * out.tau_y_Nm, 1e-2 * std::fabs(out.tau_y_Nm));
  EXPECT_NEAR(out.value_x, 10 * 0.05 * 0.05, 1e-4);
}

TEST(Standing, OutOfRangeAndNonFinite) {
  auto tx = stand_table(tables::Subsystem::kStandX, 1.0f);
  auto ty = stand_table(tables::Subsystem::kStandY, 1.0f);
  StandingController sc;
  StandingOutputs out;
  StandingInputs in;
  EXPECT_EQ(sc.step(in, out), Status::kNotReady);
  ASSERT_EQ(StandingController::build(tx->view, ty->view, StandingConfig{}, &sc), Status::kOk);
  in.c_m[1] = 0.5;
  EXPECT_EQ(sc.step(in, out), Status::kOutOfRange);
  EXPECT_TRUE(out.out_of_range);
  in.c_m[1] = NAN;
  EXPECT_EQ(sc.step(in, out), Status::kNonFinite);
  EXPECT_EQ(out.cddot_des_mps2[0], 0.0);
  EXPECT_EQ(StandingController::build(tx->view, tx->view, StandingConfig{}, nullptr),
            Status::kInvalidArgument);
}

}  // namespace
