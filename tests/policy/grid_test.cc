// Table views: multilinear interpolation is exact for multilinear functions,
// clamped at the edges with an out-of-range flag, identical for int16 tables
// up to the quantisation step; parabolic fits and their sums.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stride/core/policy/fit.h"
#include "stride/core/policy/grid.h"
#include "synthetic.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;
using stride::test::make_table;

// A multilinear function of 4 variables (bilinear terms between all pairs).
void multilinear4(const float* x, float* o) {
  o[0] = 1.0f + 2.0f * x[0] - 3.0f * x[1] + 0.5f * x[2] + 1.5f * x[3] + 0.7f * x[0] * x[1] -
         0.4f * x[2] * x[3] + 0.3f * x[0] * x[1] * x[2] * x[3];
  o[1] = -x[0] + x[3];
}

TEST(GridTable, ExactForMultilinearFunctionsIn2D3D4D) {
  std::mt19937 rng(1);
  const tables::Axis a0{-1.0f, 1.0f, 9}, a1{0.0f, 2.0f, 5}, a2{-0.5f, 0.5f, 11}, a3{0.0f, 0.6f, 7};
  auto t4 = make_table(tables::Subsystem::kSagittalSingle, {a0, a1, a2, a3}, 2, multilinear4);
  auto t3 = make_table(tables::Subsystem::kSwingX, {a0, a1, a2}, 2, [](const float* x, float* o) {
    const float y[4] = {x[0], x[1], x[2], 0.2f};
    multilinear4(y, o);
  });
  auto t2 = make_table(tables::Subsystem::kStandX, {a0, a1}, 2, [](const float* x, float* o) {
    const float y[4] = {x[0], x[1], 0.1f, 0.2f};
    multilinear4(y, o);
  });
  GridTable<4> g4;
  GridTable<3> g3;
  GridTable<2> g2;
  ASSERT_EQ(GridTable<4>::make(t4->view, 2, &g4), Status::kOk);
  ASSERT_EQ(GridTable<3>::make(t3->view, 2, &g3), Status::kOk);
  ASSERT_EQ(GridTable<2>::make(t2->view, 2, &g2), Status::kOk);
  std::uniform_real_distribution<float> u0(-1, 1), u1(0, 2), u2(-0.5f, 0.5f), u3(0, 0.6f);
  for (int i = 0; i < 2000; ++i) {
    const float x[4] = {u0(rng), u1(rng), u2(rng), u3(rng)};
    float ref[2];
    multilinear4(x, ref);
    bool oor = false;
    EXPECT_NEAR(g4.lookup(0, x, &oor), ref[0], 2e-4f);
    EXPECT_NEAR(g4.lookup(1, x, &oor), ref[1], 2e-5f);
    const float y[4] = {x[0], x[1], x[2], 0.2f};
    multilinear4(y, ref);
    const float x3[3] = {x[0], x[1], x[2]};
    EXPECT_NEAR(g3.lookup(0, x3, &oor), ref[0], 2e-4f);
    const float z[4] = {x[0], x[1], 0.1f, 0.2f};
    multilinear4(z, ref);
    const float x2[2] = {x[0], x[1]};
    EXPECT_NEAR(g2.lookup(0, x2, &oor), ref[0], 2e-4f);
    EXPECT_FALSE(oor);
  }
}

TEST(GridTable, GridPointsReproduceStoredValuesExactly) {
  const tables::Axis a0{-1.0f, 1.0f, 9}, a1{0.0f, 2.0f, 5}, a2{-0.5f, 0.5f, 11};
  auto t = make_table(tables::Subsystem::kSwingX, {a0, a1, a2}, 1, [](const float* x, float* o) {
    o[0] = std::sin(3 * x[0]) + x[1] * x[1] * x[2];  // not multilinear
  });
  GridTable<3> g;
  ASSERT_EQ(GridTable<3>::make(t->view, 1, &g), Status::kOk);
  for (std::uint32_t i = 0; i < 9; ++i)
    for (std::uint32_t j = 0; j < 5; ++j)
      for (std::uint32_t k = 0; k < 11; ++k) {
        const float x[3] = {g.axis_value(0, i), g.axis_value(1, j), g.axis_value(2, k)};
        bool oor = false;
        EXPECT_NEAR(g.lookup(0, x, &oor), g.at(0, (i * 5 + j) * 11 + k), 1e-5f);
        EXPECT_FALSE(oor) << i << " " << j << " " << k;
      }
}

TEST(GridTable, ClampsAtEdgesAndFlagsOutOfRange) {
  const tables::Axis a0{-1.0f, 1.0f, 5}, a1{0.0f, 2.0f, 5};
  auto t = make_table(tables::Subsystem::kStandX, {a0, a1}, 1,
                      [](const float* x, float* o) { o[0] = x[0] + 10 * x[1]; });
  GridTable<2> g;
  ASSERT_EQ(GridTable<2>::make(t->view, 1, &g), Status::kOk);
  bool oor = false;
  const float inside[2] = {0.5f, 1.0f};
  EXPECT_NEAR(g.lookup(0, inside, &oor), 10.5f, 1e-5f);
  EXPECT_FALSE(oor);
  const float lo[2] = {-3.0f, 1.0f};
  EXPECT_NEAR(g.lookup(0, lo, &oor), -1.0f + 10.0f, 1e-5f);  // clamped to x0 = -1
  EXPECT_TRUE(oor);
  oor = false;
  const float hi[2] = {0.0f, 7.0f};
  EXPECT_NEAR(g.lookup(0, hi, &oor), 20.0f, 1e-5f);  // clamped to x1 = 2
  EXPECT_TRUE(oor);
  oor = false;
  const float nan[2] = {NAN, 1.0f};
  const float v = g.lookup(0, nan, &oor);
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_TRUE(oor);
  oor = false;
  const float edge[2] = {1.0f, 2.0f};  // exactly on the last grid point: not out of range
  EXPECT_NEAR(g.lookup(0, edge, &oor), 21.0f, 1e-5f);
  EXPECT_FALSE(oor);
}

TEST(GridTable, Int16MatchesFloatWithinQuantisationStep) {
  const tables::Axis a0{-1.0f, 1.0f, 9}, a1{0.0f, 2.0f, 5}, a2{-0.5f, 0.5f, 11}, a3{0.0f, 0.6f, 7};
  auto tf = make_table(tables::Subsystem::kSagittalSingle, {a0, a1, a2, a3}, 2, [](const float* x, float* o) {
    o[0] = 20.0f * std::cos(x[0] * x[1]) + x[2] * x[3];
    o[1] = 300.0f * x[0];
  });
  auto tq = stride::test::quantise(*tf);
  GridTable<4> gf, gq;
  ASSERT_EQ(GridTable<4>::make(tf->view, 2, &gf), Status::kOk);
  ASSERT_EQ(GridTable<4>::make(tq->view, 2, &gq), Status::kOk);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.2f, 0.6f);
  for (int i = 0; i < 1000; ++i) {
    const float x[4] = {u(rng), u(rng) + 0.5f, u(rng) * 0.5f, u(rng) + 0.1f};
    for (int f = 0; f < 2; ++f) {
      const float step = tq->view.fields[f].scale;
      EXPECT_NEAR(gq.lookup(f, x), gf.lookup(f, x), step);
    }
  }
}

TEST(GridTable, RejectsBadViews) {
  const tables::Axis a0{-1.0f, 1.0f, 5}, a1{0.0f, 2.0f, 5};
  auto t = make_table(tables::Subsystem::kStandX, {a0, a1}, 1, [](const float*, float* o) { o[0] = 0; });
  GridTable<3> g3;
  EXPECT_EQ(GridTable<3>::make(t->view, 1, &g3), Status::kBadAxes);  // wrong rank
  GridTable<2> g2;
  EXPECT_EQ(GridTable<2>::make(t->view, 2, &g2), Status::kBadAxes);  // too few fields
  tables::TableView v = t->view;
  v.axes[1].n = 1;
  EXPECT_EQ(GridTable<2>::make(v, 1, &g2), Status::kBadAxes);
  v = t->view;
  v.field_data[0] = nullptr;
  EXPECT_EQ(GridTable<2>::make(v, 1, &g2), Status::kBadSize);
  EXPECT_FALSE(g2.valid());
}

TEST(Parabola, SumIsExact) {
  const Parabola p{1.0f, 0.2f, 3.0f}, q{2.0f, -0.1f, 5.0f};
  const Parabola s = add(p, q);
  for (float u = -1.0f; u <= 1.0f; u += 0.05f) EXPECT_NEAR(s.eval(u), p.eval(u) + q.eval(u), 1e-4f);
  EXPECT_NEAR(s.u0, (3.0f * 0.2f - 5.0f * 0.1f) / 8.0f, 1e-6f);
}

TEST(Parabola, FitRecoversAParabolaAndPinsEdgeMinima) {
  float f[21];
  const float h = 0.05f;
  for (int i = 0; i < 21; ++i) {
    const float u = -0.5f + h * i;
    f[i] = 0.7f + 4.0f * (u - 0.123f) * (u - 0.123f);
  }
  const Parabola p = fit_samples(f, 1, 21, -0.5f, h);
  EXPECT_NEAR(p.u0, 0.123f, 1e-4f);
  EXPECT_NEAR(p.a, 4.0f, 1e-3f);
  EXPECT_NEAR(p.v0, 0.7f, 1e-4f);
  // Monotone: the minimum is the last point; the vertex stays near the grid.
  for (int i = 0; i < 21; ++i) f[i] = 3.0f - 0.5f * i;
  const Parabola e = fit_samples(f, 1, 21, -0.5f, h);
  EXPECT_LE(e.u0, 0.5f + h + 1e-6f);
  EXPECT_GE(e.a, 0.0f);
  EXPECT_NEAR(e.eval(0.5f), f[20], 0.05f);
}

TEST(Parabola, BuildFitTableOverLastAndFirstAxes) {
  const tables::Axis ac{-0.3f, 0.3f, 7}, av{-1.0f, 1.0f, 5}, at{0.0f, 0.6f, 7}, ax{-0.25f, 0.65f, 37};
  auto t = make_table(tables::Subsystem::kSagittalSingle, {ac, av, at, ax}, 1, [](const float* x, float* o) {
    const float x0 = 0.1f + 0.3f * x[1] * x[2] + x[0];
    o[0] = x[2] + (2.0f + x[2]) * (x[3] - x0) * (x[3] - x0);
  });
  auto fit = stride::test::make_fit(*t, 3, tables::Subsystem::kFitSagittal);
  ASSERT_NE(fit, nullptr);
  EXPECT_EQ(fit->view.rank, 3);
  EXPECT_EQ(fit->view.num_fields, 3);
  GridTable<3> g;
  ASSERT_EQ(GridTable<3>::make(fit->view, 3, &g), Status::kOk);
  for (std::uint32_t i = 0; i < 7; ++i)
    for (std::uint32_t j = 0; j < 5; ++j)
      for (std::uint32_t k = 0; k < 7; ++k) {
        const float c = g.axis_value(0, i), v = g.axis_value(1, j), tt = g.axis_value(2, k);
        const float x0 = 0.1f + 0.3f * v * tt + c;
        const std::size_t idx = (i * 5 + j) * 7 + k;
        if (x0 > -0.2f && x0 < 0.6f) {
          EXPECT_NEAR(g.at(1, idx), x0, 1e-3f);
          EXPECT_NEAR(g.at(2, idx), 2.0f + tt, 1e-2f);
          EXPECT_NEAR(g.at(0, idx), tt, 1e-3f);
        }
      }
  // Swing-style: fit over the first axis.
  const tables::Axis ae{-0.5f, 0.5f, 41};
  auto s = make_table(tables::Subsystem::kSwingX, {ae, av, at}, 1, [](const float* x, float* o) {
    o[0] = 3.0f * (x[0] + 0.1f * x[1]) * (x[0] + 0.1f * x[1]) + x[2];
  });
  auto sf = stride::test::make_fit(*s, 0, tables::Subsystem::kFitSwingX);
  ASSERT_NE(sf, nullptr);
  EXPECT_EQ(sf->view.rank, 2);
  GridTable<2> gs;
  ASSERT_EQ(GridTable<2>::make(sf->view, 3, &gs), Status::kOk);
  const float q[2] = {0.5f, 0.3f};
  EXPECT_NEAR(gs.lookup(1, q), -0.05f, 1e-3f);
  EXPECT_NEAR(gs.lookup(2, q), 3.0f, 1e-2f);
  float small[3];
  tables::TableView out;
  EXPECT_EQ(build_parabolic_fit(t->view, 3, tables::Subsystem::kFitSagittal, small, 3, &out),
            Status::kBadSize);
}

}  // namespace
