// The default table set embedded in the binary: complete, valid, within budget,
// and good enough that a point-mass LIPM walker on the sagittal tables alone
// accelerates from rest toward v_des.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "stride/core/tables/blob.h"
#include "stride/tables/blobs.h"
#include "stride/tables/constants.h"
#include "table_interp.h"

namespace ct = stride::core::tables;
using stride::core::Status;

namespace {

ct::TableView must_load(const char* name, ct::Subsystem sub, int rank) {
  const auto* b = stride::tables::find_embedded_blob(name);
  EXPECT_NE(b, nullptr) << name;
  ct::TableView v;
  if (b == nullptr) return v;
  ct::TableExpectation e;
  e.subsystem = sub;
  e.rank = static_cast<std::uint8_t>(rank);
  e.min_fields = 2;
  EXPECT_EQ(ct::load_table(b->data, b->size, e, &v), Status::kOk) << name;
  return v;
}

}  // namespace

TEST(EmbeddedTables, AllPresentValidAndWithinBudget) {
  std::uint64_t total = 0;
  for (const auto& b : stride::tables::embedded_blobs()) {
    ct::TableView v;
    EXPECT_EQ(ct::load_any_table(b.data, b.size, &v), Status::kOk) << b.name;
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.data) % 16u, 0u) << b.name;
    total += b.size;
  }
  std::printf("embedded tables: %zu blobs, %.2f MiB\n", stride::tables::embedded_blobs().size(), total / 1048576.0);
  EXPECT_LE(total, 64ull << 20);
  const char* vdes[] = {"0.00", "0.25", "0.50", "0.56", "0.63", "0.80", "1.00", "1.20"};
  for (const char* v : vdes) {
    const std::string s = v;
    must_load(("sagittal_single_v" + s).c_str(), ct::Subsystem::kSagittalSingle, 4);
    must_load(("sagittal_double_v" + s).c_str(), ct::Subsystem::kSagittalDouble, 3);
    const auto* f = stride::tables::find_embedded_blob("sagittal_fit_v" + s);
    ASSERT_NE(f, nullptr);
    ct::TableView fv;
    ct::TableExpectation e;
    e.subsystem = ct::Subsystem::kFitSagittal;
    e.rank = 3;
    e.min_fields = 3;
    EXPECT_EQ(ct::load_table(f->data, f->size, e, &fv), Status::kOk);
    EXPECT_NEAR(fv.v_des_mps, std::stof(s), 1e-6);
  }
  must_load("coronal_single", ct::Subsystem::kCoronalSingle, 4);
  must_load("coronal_double", ct::Subsystem::kCoronalDouble, 3);
  must_load("swing_x", ct::Subsystem::kSwingX, 3);
  must_load("swing_y", ct::Subsystem::kSwingY, 3);
  must_load("swing_z", ct::Subsystem::kSwingZ, 3);
  must_load("stand_x", ct::Subsystem::kStandX, 2);
  must_load("stand_y", ct::Subsystem::kStandY, 2);
  EXPECT_NE(stride::tables::find_embedded_blob("coronal_fit"), nullptr);
  EXPECT_NE(stride::tables::find_embedded_blob("swing_x_fit"), nullptr);
  EXPECT_NE(stride::tables::find_embedded_blob("swing_y_fit"), nullptr);
  EXPECT_EQ(stride::tables::find_embedded_blob("no_such_table"), nullptr);
}

namespace {

// Sagittal point-mass walker: LIPM CoM, ideal feet, coordinator = brute-force
// argmin of V_s over the stored (t_td, x_td) / t_t grid at 400 Hz.
struct Walk {
  double mean_speed_late = 0.0;  // m/s over the last 4 s
  int steps = 0;
  bool fell = false;
};

Walk walk(double v_des, double duration_s) {
  char name[64];
  std::snprintf(name, sizeof name, "sagittal_single_v%.2f", v_des);
  const ct::TableView ss = must_load(name, ct::Subsystem::kSagittalSingle, 4);
  std::snprintf(name, sizeof name, "sagittal_double_v%.2f", v_des);
  const ct::TableView ds = must_load(name, ct::Subsystem::kSagittalDouble, 3);
  namespace k = stride::tables;
  const double dt = k::kControlPeriod_s, m = k::kMass_kg, h = k::kLipmHeight_m;
  double c = 0.0, cd = 0.0, x_world = 0.0, foot_world = 0.0;
  bool single = false;
  Walk w;
  double late_start_x = 0.0;
  const double late_t0 = duration_s - 4.0;
  for (double t = 0.0; t < duration_s; t += dt) {
    if (t >= late_t0 && t - dt < late_t0) late_start_x = foot_world + c;
    double tau = 0.0;
    if (single) {
      double best = 1e300, bt = 0, bx = 0;
      for (std::uint32_t i = 0; i < ss.axes[2].n; ++i)
        for (std::uint32_t j = 0; j < ss.axes[3].n; ++j) {
          const double x[4] = {c, cd, ss.axes[2].min + i * ss.axes[2].step(), ss.axes[3].min + j * ss.axes[3].step()};
          const double v = stride::test::table_interp(ss, 0, x);
          if (v < best) best = v, bt = x[2], bx = x[3];
        }
      if (bt <= 1e-9) {  // touch down now
        foot_world += bx;
        c -= bx;
        single = false;
        ++w.steps;
      } else {
        const double x[4] = {c, cd, bt, bx};
        tau = stride::test::table_interp(ss, 1, x);
      }
    } else {
      double best = 1e300, bt = 0;
      for (std::uint32_t i = 0; i < ds.axes[2].n; ++i) {
        const double x[3] = {c, cd, ds.axes[2].min + i * ds.axes[2].step()};
        const double v = stride::test::table_interp(ds, 0, x);
        if (v < best) best = v, bt = x[2];
      }
      if (bt <= 1e-9) {
        single = true;
      } else {
        const double x[3] = {c, cd, bt};
        tau = stride::test::table_interp(ds, 1, x);
      }
    }
    const double acc = (single ? k::kOmegaSq_1ps2 * c : 0.0) + tau / (m * h);
    c += cd * dt + 0.5 * acc * dt * dt;
    cd += acc * dt;
    if (std::fabs(c) > 0.6) {
      w.fell = true;
      break;
    }
  }
  x_world = foot_world + c;
  w.mean_speed_late = (x_world - late_start_x) / 4.0;
  return w;
}

}  // namespace

TEST(EmbeddedTables, SagittalPointMassWalkerReachesDesiredSpeed) {
  for (double v_des : {0.56, 1.0}) {
    const Walk w = walk(v_des, 10.0);
    std::printf("v_des %.2f: %d steps, mean speed over the last 4 s %.3f m/s%s\n", v_des, w.steps,
                w.mean_speed_late, w.fell ? " (FELL)" : "");
    EXPECT_FALSE(w.fell);
    EXPECT_GT(w.steps, 10);
    EXPECT_NEAR(w.mean_speed_late, v_des, 0.15 * v_des);
  }
}

TEST(EmbeddedTables, StandingStillAtZeroSpeed) {
  const Walk w = walk(0.0, 6.0);
  EXPECT_FALSE(w.fell);
  EXPECT_NEAR(w.mean_speed_late, 0.0, 0.05);
}
