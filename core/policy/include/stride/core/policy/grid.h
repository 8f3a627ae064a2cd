#pragma once
/// @file
/// Typed, rank-checked views over a tables::TableView with multilinear
/// interpolation, clamped at the grid edges, with an out-of-range flag.
///
/// A GridTable<R> is built once (validation, strides, inverse steps) and is
/// then immutable; every lookup is header-only, allocation-free, branch-light
/// and real-time safe. Both storage kinds of the contract are handled: float32
/// and int16 affine (value = offset + scale * raw; interpolating the raw
/// integers and applying the affine map once is exact because the map is affine).
///
/// Two-step use when several fields are read at one point (value and control):
///   auto s = table.locate({c_x, cdot_x, t_td, x_td});   // weights, once
///   float v = table.sample(0, s), u = table.sample(1, s);
/// Axis order is the table's (last axis fastest); coordinates are in the table's
/// units (metres, m/s, seconds), frame as documented for each Subsystem.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "stride/core/status.h"
#include "stride/core/tables/table.h"

namespace stride::core::policy {

/// Where a point falls on a grid of rank R: the lower corner's linear index and
/// the fractional position along each axis. Plain data, cheap to copy.
template <int R>
struct Stencil {
  std::size_t base = 0;       ///< linear index of the lower corner
  float frac[R]{};            ///< in [0, 1] along each axis
  bool out_of_range = false;  ///< some coordinate was outside [min, max] (or NaN) and was clamped
};

/// Position along one axis (used for precomputed slices along the last axis).
struct AxisPos {
  std::uint32_t i = 0;  ///< lower grid index, 0..n-2
  float f = 0.0f;       ///< fraction towards i+1
  bool out_of_range = false;
};

/// A rank-R table view with interpolation. Default-constructed: empty (valid() false).
template <int R>
class GridTable {
  static_assert(R >= 1 && R <= tables::kMaxRank, "rank out of range");

 public:
  GridTable() = default;

  /// Validates `view` (rank R, at least `min_fields` fields, n >= 2 and max > min
  /// on every axis, non-null data) and builds the view. Not RT-critical (called at start).
  [[nodiscard]] static Status make(const tables::TableView& view, int min_fields, GridTable* out) noexcept {
    if (out == nullptr) return Status::kInvalidArgument;
    if (view.rank != R || view.num_fields < min_fields || view.num_fields > tables::kMaxFields)
      return Status::kBadAxes;
    GridTable t;
    t.view_ = view;
    std::size_t stride = 1;
    for (int k = R - 1; k >= 0; --k) {
      const tables::Axis& a = view.axes[k];
      if (a.n < 2 || !(a.max > a.min) || !std::isfinite(a.min) || !std::isfinite(a.max))
        return Status::kBadAxes;
      t.min_[k] = a.min;
      t.max_[k] = a.max;
      t.inv_step_[k] = static_cast<float>(a.n - 1) / (a.max - a.min);
      t.last_[k] = static_cast<float>(a.n - 1);
      t.n_[k] = a.n;
      t.stride_[k] = stride;
      stride *= a.n;
    }
    for (int f = 0; f < view.num_fields; ++f) {
      if (view.field_data[f] == nullptr) return Status::kBadSize;
      if (view.fields[f].quant != tables::Quant::kFloat32 && view.fields[f].quant != tables::Quant::kInt16)
        return Status::kBadSize;
    }
    t.valid_ = true;
    *out = t;
    return Status::kOk;
  }

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] const tables::TableView& view() const noexcept { return view_; }
  [[nodiscard]] std::size_t stride(int k) const noexcept { return stride_[k]; }
  [[nodiscard]] std::uint32_t n(int k) const noexcept { return n_[k]; }
  [[nodiscard]] float axis_min(int k) const noexcept { return min_[k]; }
  [[nodiscard]] float axis_max(int k) const noexcept { return max_[k]; }
  [[nodiscard]] float axis_step(int k) const noexcept { return 1.0f / inv_step_[k]; }
  /// Grid coordinate of point i on axis k.
  [[nodiscard]] float axis_value(int k, std::uint32_t i) const noexcept {
    return min_[k] + static_cast<float>(i) / inv_step_[k];
  }

  /// Position of coordinate x on axis k (clamped; NaN -> min, flagged).
  [[nodiscard]] AxisPos axis_pos(int k, float x) const noexcept {
    AxisPos p;
    float u = (x - min_[k]) * inv_step_[k];
    constexpr float kTol = 1e-4f;  // grid units: rounding at the edges is not "out of range"
    if (!(u >= -kTol)) {           // also catches NaN
      p.out_of_range = true;
      u = 0.0f;
    } else if (u > last_[k] + kTol) {
      p.out_of_range = true;
      u = last_[k];
    }
    if (u < 0.0f) u = 0.0f;
    if (u > last_[k]) u = last_[k];
    // Snap to a grid point within float rounding, so grid points read back exactly
    // (matters next to steep or "infeasible" values).
    const float r = std::floor(u + 0.5f);
    if (std::fabs(u - r) < 2e-5f) u = r;
    std::uint32_t i = static_cast<std::uint32_t>(u);
    if (i > n_[k] - 2) i = n_[k] - 2;
    p.i = i;
    p.f = u - static_cast<float>(i);
    return p;
  }

  /// Interpolation weights for point x (all R coordinates).
  [[nodiscard]] Stencil<R> locate(const float (&x)[R]) const noexcept {
    Stencil<R> s;
    for (int k = 0; k < R; ++k) {
      const AxisPos p = axis_pos(k, x[k]);
      s.base += p.i * stride_[k];
      s.frac[k] = p.f;
      s.out_of_range |= p.out_of_range;
    }
    return s;
  }

  /// Interpolated value of `field` at a located point.
  [[nodiscard]] float sample(int field, const Stencil<R>& s) const noexcept {
    const tables::FieldDesc& d = view_.fields[field];
    if (d.quant == tables::Quant::kFloat32) {
      return interp<0>(static_cast<const float*>(view_.field_data[field]) + s.base, s.frac);
    }
    const float raw = interp<0>(static_cast<const std::int16_t*>(view_.field_data[field]) + s.base, s.frac);
    return d.offset + d.scale * raw;
  }

  /// One-shot lookup; ORs the out-of-range flag into *oor when oor is non-null.
  [[nodiscard]] float lookup(int field, const float (&x)[R], bool* oor = nullptr) const noexcept {
    const Stencil<R> s = locate(x);
    if (oor != nullptr) *oor |= s.out_of_range;
    return sample(field, s);
  }

  /// Raw grid value of `field` at linear index idx (dequantised).
  [[nodiscard]] float at(int field, std::size_t idx) const noexcept {
    const tables::FieldDesc& d = view_.fields[field];
    if (d.quant == tables::Quant::kFloat32) return static_cast<const float*>(view_.field_data[field])[idx];
    return d.offset +
           d.scale * static_cast<float>(static_cast<const std::int16_t*>(view_.field_data[field])[idx]);
  }

  /// Interpolates over the first R-1 axes with the given (R-1)-stencil `s`
  /// (base and fractions for axes 0..R-2) and along the last axis at `p`.
  /// Used to sweep the last axis (t_td, t_t) cheaply for a fixed state.
  [[nodiscard]] float sample_sweep(int field, std::size_t base, const float* frac, AxisPos p) const noexcept {
    float fr[R];
    for (int k = 0; k < R - 1; ++k) fr[k] = frac[k];
    fr[R - 1] = p.f;
    Stencil<R> s;
    s.base = base + p.i;
    for (int k = 0; k < R; ++k) s.frac[k] = fr[k];
    return sample(field, s);
  }

  /// Stencil over the first R-1 axes only (last axis left at index 0, fraction 0).
  [[nodiscard]] Stencil<R> locate_leading(const float* x) const noexcept {
    Stencil<R> s;
    for (int k = 0; k < R - 1; ++k) {
      const AxisPos p = axis_pos(k, x[k]);
      s.base += p.i * stride_[k];
      s.frac[k] = p.f;
      s.out_of_range |= p.out_of_range;
    }
    return s;
  }

 private:
  template <int K, typename T>
  [[nodiscard]] float interp(const T* d, const float* frac) const noexcept {
    if constexpr (K == R - 1) {
      const float a = static_cast<float>(d[0]);
      const float b = static_cast<float>(d[1]);
      return a + frac[K] * (b - a);
    } else {
      const float a = interp<K + 1>(d, frac);
      const float b = interp<K + 1>(d + stride_[K], frac);
      return a + frac[K] * (b - a);
    }
  }

  tables::TableView view_{};
  float min_[R]{};
  float max_[R]{};
  float inv_step_[R]{};
  float last_[R]{};
  std::uint32_t n_[R]{};
  std::size_t stride_[R]{};
  bool valid_ = false;
};

}  // namespace stride::core::policy
