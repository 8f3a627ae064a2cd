#pragma once
// Synthetic tables for the policy tests: owning float (or int16) tables built
// from functions, and a full bundle of walking tables with smooth, partly
// non-parabolic value functions (for the coordinator-vs-brute-force test).
// Test code: heap allowed.

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/fit.h"
#include "stride/core/tables/table.h"

namespace stride::test {

namespace ct = stride::core::tables;
namespace cp = stride::core::policy;

struct OwnedTable {
  std::vector<std::vector<float>> f;         // float fields
  std::vector<std::vector<std::int16_t>> q;  // int16 fields (quantised variant)
  ct::TableView view{};
};

using FieldFn = std::function<void(const float* x, float* out)>;

inline std::unique_ptr<OwnedTable> make_table(ct::Subsystem id, const std::vector<ct::Axis>& axes,
                                              int nfields, const FieldFn& fn, float v_des = 0.0f) {
  auto t = std::make_unique<OwnedTable>();
  t->view.subsystem = id;
  t->view.v_des_mps = v_des;
  t->view.rank = static_cast<std::uint8_t>(axes.size());
  t->view.num_fields = static_cast<std::uint8_t>(nfields);
  for (std::size_t k = 0; k < axes.size(); ++k) t->view.axes[k] = axes[k];
  const std::size_t P = t->view.num_points();
  t->f.assign(nfields, std::vector<float>(P));
  std::vector<std::uint32_t> idx(axes.size(), 0);
  float x[4], out[4];
  for (std::size_t p = 0; p < P; ++p) {
    for (std::size_t k = 0; k < axes.size(); ++k)
      x[k] = axes[k].min +
             (axes[k].max - axes[k].min) * static_cast<float>(idx[k]) / static_cast<float>(axes[k].n - 1);
    fn(x, out);
    for (int fi = 0; fi < nfields; ++fi) t->f[fi][p] = out[fi];
    for (int k = static_cast<int>(axes.size()) - 1; k >= 0; --k) {
      if (++idx[k] < axes[k].n) break;
      idx[k] = 0;
    }
  }
  for (int fi = 0; fi < nfields; ++fi) {
    t->view.fields[fi] = ct::FieldDesc{};
    t->view.field_data[fi] = t->f[fi].data();
  }
  return t;
}

/// An int16 affine copy of a float table (scale from the field's range).
inline std::unique_ptr<OwnedTable> quantise(const OwnedTable& src) {
  auto t = std::make_unique<OwnedTable>();
  t->view = src.view;
  t->q.resize(src.f.size());
  for (std::size_t fi = 0; fi < src.f.size(); ++fi) {
    float lo = src.f[fi][0], hi = lo;
    for (float v : src.f[fi]) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    const float offset = 0.5f * (lo + hi);
    const float scale = hi > lo ? (hi - lo) / 65000.0f : 1.0f;
    t->q[fi].resize(src.f[fi].size());
    for (std::size_t i = 0; i < src.f[fi].size(); ++i)
      t->q[fi][i] = static_cast<std::int16_t>(std::lround((src.f[fi][i] - offset) / scale));
    t->view.fields[fi] = ct::FieldDesc{ct::Quant::kInt16, scale, offset};
    t->view.field_data[fi] = t->q[fi].data();
  }
  return t;
}

inline std::unique_ptr<OwnedTable> make_fit(const OwnedTable& src, int axis, ct::Subsystem id) {
  auto t = std::make_unique<OwnedTable>();
  const std::size_t P = cp::fit_num_points(src.view, axis);
  t->f.assign(1, std::vector<float>(3 * P));
  const core::Status s =
      cp::build_parabolic_fit(src.view, axis, id, t->f[0].data(), t->f[0].size(), &t->view);
  if (s != core::Status::kOk) return nullptr;
  return t;
}

/// A bundle of tables with the storage that backs them.
struct Bundle {
  std::vector<std::unique_ptr<OwnedTable>> store;
  cp::PolicyTables tables{};
  const ct::TableView& keep(std::unique_ptr<OwnedTable> t) {
    store.push_back(std::move(t));
    return store.back()->view;
  }
};

/// Smooth synthetic walking tables (not physical; shaped like the real ones:
/// a t_td preference that depends on the state, a touchdown place that depends
/// on state and t_td, non-parabolic terms in x_td / y_td, swing costs growing
/// as t_td -> 0 unless the foot is near the target). Coefficients from `seed`.
inline Bundle make_synthetic_bundle(std::uint32_t seed, int num_sagittal = 2) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(0.5f, 1.5f);
  const float a1 = U(rng), a2 = U(rng), a3 = U(rng), a4 = U(rng), a5 = U(rng), a6 = U(rng);
  Bundle b;
  // The grids of the stored default tables (tables/specs/*.json after decimation).
  const ct::Axis ac{-0.35f, 0.45f, 41}, av{-0.6f, 1.8f, 49}, at{0.0f, 0.6f, 31}, ax{-0.25f, 0.65f, 19};
  const ct::Axis acy{-0.25f, 0.40f, 41}, avy{-1.2f, 1.2f, 49}, ay{0.05f, 0.55f, 26}, att{0.0f, 0.2f, 11};
  const ct::Axis ae{-0.8f, 0.8f, 41}, aed{-3.0f, 3.0f, 41}, az{-0.02f, 0.15f, 41}, azd{-1.5f, 1.5f, 41};
  b.tables.num_sagittal = num_sagittal;
  for (int i = 0; i < num_sagittal; ++i) {
    const float vdes = 0.3f + 0.3f * static_cast<float>(i);
    auto single = make_table(
        ct::Subsystem::kSagittalSingle, {ac, av, at, ax}, 2,
        [=](const float* x, float* o) {
          const float c = x[0], v = x[1], t = x[2], xt = x[3];
          const float x0 = 0.15f + a1 * 0.25f * v * (0.2f + t) + 0.3f * c;
          const float t0 = 0.35f - 0.3f * c - 0.1f * (v - vdes);
          const float d = xt - x0;
          o[0] = 2.0f * (v - vdes) * (v - vdes) + 3.0f * a2 * (t - t0) * (t - t0) +
                 (4.0f + 6.0f * t) * d * d + 8.0f * a3 * d * d * d * d + 0.5f * std::sin(3.0f * xt) * 0.05f;
          o[1] = -200.0f * (v - vdes) - 100.0f * c + 50.0f * d;
        },
        vdes);
    auto dbl = make_table(
        ct::Subsystem::kSagittalDouble, {ac, av, att}, 2,
        [=](const float* x, float* o) {
          const float c = x[0], v = x[1], t = x[2];
          const float t0 = 0.1f + 0.2f * c;
          o[0] = 2.0f * (v - vdes) * (v - vdes) + 4.0f * (t - t0) * (t - t0) + c * c;
          o[1] = -150.0f * (v - vdes) - 80.0f * c;
        },
        vdes);
    auto fit = make_fit(*single, 3, ct::Subsystem::kFitSagittal);
    b.tables.sagittal[i].single = b.keep(std::move(single));
    b.tables.sagittal[i].dbl = b.keep(std::move(dbl));
    b.tables.sagittal[i].fit = b.keep(std::move(fit));
  }
  auto cs = make_table(ct::Subsystem::kCoronalSingle, {acy, avy, at, ay}, 2, [=](const float* x, float* o) {
    const float c = x[0], v = x[1], t = x[2], yt = x[3];
    const float y0 = 0.2f + a4 * 0.3f * v * (0.15f + t) + 0.5f * (c - 0.1f);
    const float t0 = 0.35f - 0.8f * (v > 0.0f ? v : 0.0f) * a5;
    const float d = yt - y0;
    o[0] = 3.0f * (t - t0) * (t - t0) + (6.0f + 4.0f * t) * d * d + 10.0f * a6 * d * d * d * d + v * v;
    o[1] = -120.0f * v + 60.0f * d;
  });
  auto cd = make_table(ct::Subsystem::kCoronalDouble, {acy, avy, att}, 2, [=](const float* x, float* o) {
    const float c = x[0], v = x[1], t = x[2];
    o[0] = v * v + 5.0f * (t - 0.08f - 0.3f * v) * (t - 0.08f - 0.3f * v) + (c - 0.1f) * (c - 0.1f);
    o[1] = -100.0f * v;
  });
  auto cf = make_fit(*cs, 3, ct::Subsystem::kFitCoronal);
  b.tables.coronal_single = b.keep(std::move(cs));
  b.tables.coronal_double = b.keep(std::move(cd));
  b.tables.coronal_fit = b.keep(std::move(cf));
  auto swing = [=](ct::Subsystem id, float k) {
    return make_table(id, {ae, aed, at}, 2, [=](const float* x, float* o) {
      const float e = x[0], ed = x[1], t = x[2];
      const float T = t + 0.03f;
      const float d = e + 0.5f * ed * T;
      o[0] =
          k * (12.0f * 1e-3f * d * d / (T * T * T) + 1e-3f * ed * ed / T) + 0.02f * (t - 0.3f) * (t - 0.3f);
      o[1] = -6.0f * d / (T * T);
    });
  };
  auto sx = swing(ct::Subsystem::kSwingX, a1);
  auto sy = swing(ct::Subsystem::kSwingY, a2);
  auto sz = make_table(ct::Subsystem::kSwingZ, {az, azd, at}, 2, [=](const float* x, float* o) {
    const float z = x[0], zd = x[1], t = x[2];
    const float T = t + 0.03f;
    const float d = z + 0.5f * zd * T;
    o[0] =
        a3 * (12.0f * 1e-3f * d * d / (T * T * T) + 1e-3f * zd * zd / T) + 0.5f * (t - 0.25f) * (t - 0.25f);
    o[1] = -6.0f * d / (T * T);
  });
  auto fx = make_fit(*sx, 0, ct::Subsystem::kFitSwingX);
  auto fy = make_fit(*sy, 0, ct::Subsystem::kFitSwingY);
  b.tables.swing_x = b.keep(std::move(sx));
  b.tables.swing_y = b.keep(std::move(sy));
  b.tables.swing_z = b.keep(std::move(sz));
  b.tables.swing_x_fit = b.keep(std::move(fx));
  b.tables.swing_y_fit = b.keep(std::move(fy));
  return b;
}

}  // namespace stride::test
