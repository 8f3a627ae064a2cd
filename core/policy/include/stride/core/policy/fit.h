#pragma once
/// @file
/// Parabolic approximations of value functions along a decision axis (paper
/// IV-A-2, DESIGN.md section 4) and their analytic sums.
///
/// A Parabola is V(u) ~= v0 + a (u - u0)^2 with a >= 0. The sum of two
/// parabolas in the same variable is a parabola, so x_td*(t_td) of the summed
/// sagittal + swing-x values (and y_td*(t_td) of coronal + swing-y) is the
/// vertex of the sum. Real-time safe: plain arithmetic.
///
/// build_parabolic_fit() makes a fit table (layout documented in
/// core/tables/table.h above Quant) from a full table; it writes into a buffer
/// the caller owns and is meant for start-up (or for the DP generator).

#include <cstddef>

#include "stride/core/status.h"
#include "stride/core/tables/table.h"

namespace stride::core::policy {

/// V(u) = v0 + a (u - u0)^2, a >= 0.
struct Parabola {
  float v0 = 0.0f;  ///< value at the vertex
  float u0 = 0.0f;  ///< vertex location (m)
  float a = 0.0f;   ///< curvature (value per m^2), >= 0

  [[nodiscard]] constexpr float eval(float u) const noexcept { return v0 + a * (u - u0) * (u - u0); }
};

/// Smallest curvature used when combining (keeps the vertex of a flat sum defined).
inline constexpr float kMinCurvature = 1e-6f;

/// Sum of two parabolas in the same variable (exact).
[[nodiscard]] constexpr Parabola add(const Parabola& p, const Parabola& q) noexcept {
  const float a = p.a + q.a;
  if (a <= kMinCurvature) return Parabola{p.v0 + q.v0, 0.5f * (p.u0 + q.u0), a};
  const float u0 = (p.a * p.u0 + q.a * q.u0) / a;
  const float d = p.u0 - q.u0;
  return Parabola{p.v0 + q.v0 + (p.a * q.a / a) * d * d, u0, a};
}

/// Fits a parabola to samples f[0..n-1] at u = u_min + i h (paper: vertex at the
/// grid minimum, second difference from the neighbours). A non-convex or edge
/// minimum gives a parabola with its vertex at the minimising grid point and a
/// small curvature from the nearest convex triple.
[[nodiscard]] Parabola fit_samples(const float* f, std::size_t stride, std::uint32_t n, float u_min,
                                   float h) noexcept;

/// Number of points of the fit table made from `src` by removing axis `fit_axis`.
[[nodiscard]] std::size_t fit_num_points(const tables::TableView& src, int fit_axis) noexcept;

/// Builds the fit table of `src` (float or int16, field 0 = value) over axis
/// `fit_axis` into `buf` (3 * fit_num_points floats, field-major: v0, u0, a)
/// and describes it in *out (subsystem `id`, float32 fields, pointing into buf).
/// Returns kBadSize if buf_len is too small, kBadAxes if the axis is invalid.
[[nodiscard]] Status build_parabolic_fit(const tables::TableView& src, int fit_axis, tables::Subsystem id,
                                         float* buf, std::size_t buf_len, tables::TableView* out) noexcept;

}  // namespace stride::core::policy
