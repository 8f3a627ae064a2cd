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
  std::printf("embedded tables: %zu blobs, %.2f MiB\n", stride::tables::embedded_blobs().size(),
              total / 1048576.0);
  EXPECT_LE(total, 64ull << 20);
  const char* vdes[] = {"0.00", "0.25", "0.50", "0.56", "0.63", "0.80", "1.00", "1.10"};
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

// From rest at v_start (default: v_des), switched to the v_des tables at t_switch_s.
Walk walk(double v_des, double duration_s, double v_start = -1.0, double t_switch_s = 0.0) {
  if (v_start < 0.0) v_start = v_des;
  char name[64];
  std::snprintf(name, sizeof name, "sagittal_single_v%.2f", v_des);
  const ct::TableView ss_des = must_load(name, ct::Subsystem::kSagittalSingle, 4);
  std::snprintf(name, sizeof name, "sagittal_double_v%.2f", v_des);
  const ct::TableView ds_des = must_load(name, ct::Subsystem::kSagittalDouble, 3);
  std::snprintf(name, sizeof name, "sagittal_single_v%.2f", v_start);
  const ct::TableView ss_start = must_load(name, ct::Subsystem::kSagittalSingle, 4);
  std::snprintf(name, sizeof name, "sagittal_double_v%.2f", v_start);
  const ct::TableView ds_start = must_load(name, ct::Subsystem::kSagittalDouble, 3);
  namespace k = stride::tables;
  const double dt = k::kControlPeriod_s, m = k::kMass_kg, h = k::kLipmHeight_m;
  double c = 0.0, cd = 0.0, x_world = 0.0, foot_world = 0.0;
  bool single = false;
  Walk w;
  double late_start_x = 0.0;
  const double late_t0 = duration_s - 4.0;
  for (double t = 0.0; t < duration_s; t += dt) {
    if (t >= late_t0 && t - dt < late_t0) late_start_x = foot_world + c;
    const ct::TableView& ss = t < t_switch_s ? ss_start : ss_des;
    const ct::TableView& ds = t < t_switch_s ? ds_start : ds_des;
    double tau = 0.0;
    if (single) {
      double best = 1e300, bt = 0, bx = 0;
      for (std::uint32_t i = 0; i < ss.axes[2].n; ++i)
        for (std::uint32_t j = 0; j < ss.axes[3].n; ++j) {
          const double x[4] = {c, cd, ss.axes[2].min + i * ss.axes[2].step(),
                               ss.axes[3].min + j * ss.axes[3].step()};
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

// 0.56 from rest; the fastest set (sagittal_fast.json: reach-bounded, it does not
// start from rest on the robot either) switched to from a 0.56 walk at 4 s, with
// steps no quicker than 0.2 s. (The 1.0 set in this walker, which has no swing
// leg and so no swing cost, touches down at the c_m edge every ~0.05 s: not a gait
// test for it; the robot walks it, tools/experiments/top_speed.)
TEST(EmbeddedTables, SagittalPointMassWalkerReachesDesiredSpeed) {
  for (double v_des : {0.56, 1.1}) {
    const bool fast = v_des > 0.7;
    const Walk w = fast ? walk(v_des, 12.0, 0.56, 4.0) : walk(v_des, 10.0);
    std::printf("v_des %.2f%s: %d steps, mean speed over the last 4 s %.3f m/s%s\n", v_des,
                fast ? " (from 0.56 at 4 s)" : "", w.steps, w.mean_speed_late, w.fell ? " (FELL)" : "");
    EXPECT_FALSE(w.fell);
    EXPECT_GT(w.steps, 10);
    if (fast) {
      EXPECT_LE(w.steps, 8.0 / 0.2);  // 8 s at the fast set
    }
    EXPECT_NEAR(w.mean_speed_late, v_des, 0.15 * v_des);
  }
}

TEST(EmbeddedTables, StandingStillAtZeroSpeed) {
  const Walk w = walk(0.0, 6.0);
  EXPECT_FALSE(w.fell);
  EXPECT_NEAR(w.mean_speed_late, 0.0, 0.05);
}

namespace {

// Sagittal + coronal point-mass walker: LIPM CoM in x and y (mirrored coronal frame:
// touchdown maps c_y -> y_td - c_y, cdot_y -> -cdot_y), ideal swing feet; the shared
// decision (t_td, x_td, y_td) / t_t by brute-force argmin of V_s + V_r over the stored grids.
struct Walk2 {
  int steps = 0;
  bool fell = false;
  double min_width = 1e9, max_width = 0.0, mean_width = 0.0, speed_late = 0.0;
};

Walk2 walk2(double v_des, double duration_s, double push_y_mps) {
  char name[64];
  std::snprintf(name, sizeof name, "sagittal_single_v%.2f", v_des);
  const ct::TableView sx = must_load(name, ct::Subsystem::kSagittalSingle, 4);
  std::snprintf(name, sizeof name, "sagittal_double_v%.2f", v_des);
  const ct::TableView dx = must_load(name, ct::Subsystem::kSagittalDouble, 3);
  const ct::TableView sy = must_load("coronal_single", ct::Subsystem::kCoronalSingle, 4);
  const ct::TableView dy = must_load("coronal_double", ct::Subsystem::kCoronalDouble, 3);
  EXPECT_EQ(sx.axes[2].n, sy.axes[2].n);
  EXPECT_EQ(dx.axes[2].n, dy.axes[2].n);
  namespace k = stride::tables;
  const double dt = k::kControlPeriod_s, m = k::kMass_kg, h = k::kLipmHeight_m;
  double cx = 0.0, vx = 0.0, cy = 0.1, vy = 0.0, foot_x = 0.0, late_x0 = 0.0;
  bool single = false, pushed = false;
  Walk2 w;
  double sum = 0.0;
  const double late_t0 = duration_s - 4.0;
  for (double t = 0.0; t < duration_s; t += dt) {
    if (t >= late_t0 && t - dt < late_t0) late_x0 = foot_x + cx;
    if (!pushed && push_y_mps != 0.0 && t > 3.0 && single) {
      vy += push_y_mps;  // toward the swing side
      pushed = true;
    }
    double tx = 0.0, ty = 0.0;
    if (single) {
      double best = 1e300, bt = 0, bx = 0, by = 0;
      for (std::uint32_t i = 0; i < sx.axes[2].n; ++i) {
        const double ti = sx.axes[2].min + i * sx.axes[2].step();
        double vxm = 1e300, vym = 1e300, xi = 0, yi = 0;
        for (std::uint32_t j = 0; j < sx.axes[3].n; ++j) {
          const double x[4] = {cx, vx, ti, sx.axes[3].min + j * sx.axes[3].step()};
          const double v = stride::test::table_interp(sx, 0, x);
          if (v < vxm) vxm = v, xi = x[3];
        }
        for (std::uint32_t j = 0; j < sy.axes[3].n; ++j) {
          const double x[4] = {cy, vy, ti, sy.axes[3].min + j * sy.axes[3].step()};
          const double v = stride::test::table_interp(sy, 0, x);
          if (v < vym) vym = v, yi = x[3];
        }
        if (vxm + vym < best) best = vxm + vym, bt = ti, bx = xi, by = yi;
      }
      if (bt <= 1e-9) {
        foot_x += bx;
        cx -= bx;
        cy = by - cy;
        vy = -vy;
        single = false;
        ++w.steps;
        w.min_width = std::min(w.min_width, by);
        w.max_width = std::max(w.max_width, by);
        sum += by;
      } else {
        const double a[4] = {cx, vx, bt, bx}, b[4] = {cy, vy, bt, by};
        tx = stride::test::table_interp(sx, 1, a);
        ty = stride::test::table_interp(sy, 1, b);
      }
    } else {
      double best = 1e300, bt = 0;
      for (std::uint32_t i = 0; i < dx.axes[2].n; ++i) {
        const double ti = dx.axes[2].min + i * dx.axes[2].step();
        const double a[3] = {cx, vx, ti}, b[3] = {cy, vy, ti};
        const double v = stride::test::table_interp(dx, 0, a) + stride::test::table_interp(dy, 0, b);
        if (v < best) best = v, bt = ti;
      }
      if (bt <= 1e-9) {
        single = true;
      } else {
        const double a[3] = {cx, vx, bt}, b[3] = {cy, vy, bt};
        tx = stride::test::table_interp(dx, 1, a);
        ty = stride::test::table_interp(dy, 1, b);
      }
    }
    const double ax = (single ? k::kOmegaSq_1ps2 * cx : 0.0) + tx / (m * h);
    const double ay = (single ? k::kOmegaSq_1ps2 * cy : 0.0) + ty / (m * h);
    cx += vx * dt + 0.5 * ax * dt * dt;
    vx += ax * dt;
    cy += vy * dt + 0.5 * ay * dt * dt;
    vy += ay * dt;
    if (std::fabs(cx) > 0.6 || cy < -0.3 || cy > 0.6) {
      w.fell = true;
      break;
    }
  }
  w.mean_width = w.steps > 0 ? sum / w.steps : 0.0;
  w.speed_late = (foot_x + cx - late_x0) / 4.0;
  return w;
}

}  // namespace

TEST(EmbeddedTables, SagittalPlusCoronalPointMassWalkerKeepsTheLegsApartAndSurvivesASidePush) {
  for (double push : {0.0, 0.38}) {
    const Walk2 w = walk2(0.56, 10.0, push);
    std::printf(
        "v_des 0.56 + coronal, side push %.2f m/s: %d steps, speed over the last 4 s %.3f m/s, step "
        "width min %.3f mean %.3f max %.3f m%s\n",
        push, w.steps, w.speed_late, w.min_width, w.mean_width, w.max_width, w.fell ? " (FELL)" : "");
    EXPECT_FALSE(w.fell);
    EXPECT_GT(w.steps, 10);
    EXPECT_GE(w.min_width, 0.12) << "feet must stay apart";
    EXPECT_NEAR(w.speed_late, 0.56, 0.1);
  }
}
