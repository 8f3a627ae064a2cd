#pragma once
// Helpers shared by the coordinator's searches (coordinator.cc, search_fits.cc,
// search_scan.cc). Private to core/policy.

#include <cstdint>

#include "stride/core/policy/coordinator.h"

namespace stride::core::policy::detail {

constexpr float clampf(float v, float lo, float hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }

/// The mirror sign s (y_m = s y): -1 for left stance, +1 for right.
inline float sign_of(Side stance) noexcept { return stance == Side::kLeft ? -1.0f : 1.0f; }

/// One t sample of a search: the summed value and its parts at x_td*(t), y_td*(t) (mirrored).
struct SampleValues {
  float total, x, y, vs, vr, vx, vy, vz;
};

/// The per-sample output arrays at index k (y world-side: s * y).
inline void record_sample(CoordinatorOutputs& out, int k, float t, const SampleValues& v, float s) noexcept {
  out.t_s[k] = t;
  out.total_value[k] = v.total;
  out.v_sagittal[k] = v.vs;
  out.v_coronal[k] = v.vr;
  out.v_swing_x[k] = v.vx;
  out.v_swing_y[k] = v.vy;
  out.v_swing_z[k] = v.vz;
  out.x_td_star_m[k] = v.x;
  out.y_td_star_m[k] = s * v.y;
}

/// The vertex of the parabola through three evenly spaced values (fm, f0, fp),
/// in samples from the middle one, clamped to [-1/2, 1/2]; false if not convex.
inline bool parabolic_vertex(float fm, float f0, float fp, float* delta) noexcept {
  const float d2 = fm - 2.0f * f0 + fp;
  if (!(d2 > 0.0f)) return false;
  float d = 0.5f * (fm - fp) / d2;  // |d| <= 1/2 at a sample minimum
  if (d < -0.5f) d = -0.5f;
  if (d > 0.5f) d = 0.5f;
  *delta = d;
  return true;
}

/// Sub-samples j / m (j = 1 .. m - 1) of the intervals either side of sample
/// kbest of t[0 .. n): eval(t, k0, f) at each, k0 the interval's first sample
/// and f the fraction; eval returns false to end that interval.
template <typename Eval>
void subsample_refine(const float* t, int n, int kbest, int m, Eval&& eval) noexcept {
  for (int side = -1; side <= 1; side += 2) {
    const int k0 = side < 0 ? kbest - 1 : kbest;
    if (k0 < 0 || k0 + 1 >= n) continue;
    for (int j = 1; j < m; ++j) {
      const float f = static_cast<float>(j) / static_cast<float>(m);
      if (!eval(t[k0] + f * (t[k0 + 1] - t[k0]), k0, f)) break;
    }
  }
}

/// Out-of-range flags in subsystem order (sagittal, coronal, swing x, y, z) as an OutOfRangeBit mask.
inline std::uint8_t pack_oor(const bool (&o)[5]) noexcept {
  std::uint8_t mask = 0;
  for (int i = 0; i < 5; ++i)
    if (o[i]) mask |= static_cast<std::uint8_t>(1u << i);
  return mask;
}

}  // namespace stride::core::policy::detail
