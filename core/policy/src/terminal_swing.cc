#include "stride/core/policy/terminal_swing.h"

namespace stride::core::policy {

namespace {

float horizon(const TerminalSwingConfig& c, float T) noexcept {
  return T > static_cast<float>(c.min_horizon_s) ? T : static_cast<float>(c.min_horizon_s);
}

}  // namespace

// Minimum effort from (e, v0) to e = 0 in time T (e = p - target). For a fixed
// touchdown velocity vf the optimum is the cubic
//   a(t) = a0 + j t,  a0 = 6 D / T^2 - 2 E / T,  D = -e - v0 T,  E = vf - v0,
//   cost W int a^2 = W (12 D^2 / T^3 - 12 D E / T^2 + 4 E^2 / T)
//                  = W (E^2 / T + 12 / T^3 (e - e*)^2),  e* = -(v0 + vf) T / 2.
// With the touchdown cost Wv (vf - vr)^2 instead (k = T Wv), minimising over vf:
//   vf* = (T k vr - 2 T W v0 - 6 W e) / (T (k + 4 W)),
//   cost = c0 + A (e - e*)^2,  A = 12 W (k + W) / (T^3 (k + 4 W)),
//   e* = -T (k (v0 + vr) + 2 W v0) / (2 (k + W)),  c0 = W Wv (v0 - vr)^2 / (k + W),
// bounded by Wv (v0 - vr)^2 as T -> 0 (a late target change is not priced like
// W v0^2 / T). Wv = 0, the free end: the quadratic a0 (1 - t/T), a0 = 3 D / T^2.
namespace {

enum class TerminalKind { kHard, kFree, kCost };

TerminalKind terminal_kind(const TerminalSwingConfig& c, int axis) noexcept {
  if (c.free_touchdown_velocity[axis] || c.touchdown_velocity_weight[axis] == 0.0) return TerminalKind::kFree;
  return c.touchdown_velocity_weight[axis] < 0.0 ? TerminalKind::kHard : TerminalKind::kCost;
}

}  // namespace

Parabola terminal_parabola(const TerminalSwingConfig& c, int axis, float v0, float T) noexcept {
  const float Th = horizon(c, T);
  const float vf = static_cast<float>(c.touchdown_velocity_mps[axis]);
  const float W = static_cast<float>(c.effort_weight[axis]);
  switch (terminal_kind(c, axis)) {
    case TerminalKind::kFree:  // cost W 3 D^2 / T^3, D = -(e + v0 T)
      return Parabola{0.0f, -v0 * Th, 3.0f * W / (Th * Th * Th)};
    case TerminalKind::kCost: {
      const float Wv = static_cast<float>(c.touchdown_velocity_weight[axis]);
      const float k = Th * Wv, dv = v0 - vf;
      return Parabola{W * Wv * dv * dv / (k + W), -Th * (k * (v0 + vf) + 2.0f * W * v0) / (2.0f * (k + W)),
                      12.0f * W * (k + W) / (Th * Th * Th * (k + 4.0f * W))};
    }
    case TerminalKind::kHard:
      break;
  }
  const float E = vf - v0;
  return Parabola{W * E * E / Th, -0.5f * (v0 + vf) * Th, 12.0f * W / (Th * Th * Th)};
}

float terminal_accel(const TerminalSwingConfig& c, int axis, float e, float v0, float T) noexcept {
  const float Th = horizon(c, T);
  float vf = static_cast<float>(c.touchdown_velocity_mps[axis]);
  const float D = -e - v0 * Th;
  switch (terminal_kind(c, axis)) {
    case TerminalKind::kFree:
      return 3.0f * D / (Th * Th);
    case TerminalKind::kCost: {
      const float W = static_cast<float>(c.effort_weight[axis]);
      const float k = Th * static_cast<float>(c.touchdown_velocity_weight[axis]);
      vf = (Th * k * vf - 2.0f * Th * W * v0 - 6.0f * W * e) / (Th * (k + 4.0f * W));
      break;
    }
    case TerminalKind::kHard:
      break;
  }
  const float E = vf - v0;
  return 6.0f * D / (Th * Th) - 2.0f * E / Th;
}

float cap_terminal_value(const TerminalSwingConfig& c, float v) noexcept {
  const float cap = static_cast<float>(c.value_cap);
  return (cap > 0.0f && v > cap) ? cap : v;
}

float terminal_value(const TerminalSwingConfig& c, const TerminalTails& tl, int axis, float e, float v0,
                     float T) noexcept {
  return cap_terminal_value(c, tl.v[axis] + terminal_parabola(c, axis, v0, T).eval(e));
}

TerminalTails terminal_tails(const TerminalSwingConfig& c, const GridTable<3> (&swing)[3],
                             const float (&v)[3], float pz, bool* oor) noexcept {
  TerminalTails tl{};
  const float tsw = static_cast<float>(c.start_s);
  if (!(tsw > 0.0f)) return tl;
  for (int a = 0; a < 3; ++a) {
    const Parabola p = terminal_parabola(c, a, v[a], tsw);
    // x, y: the table at the analytic vertex; z: the table at the current state.
    const float e = a < 2 ? p.u0 : pz;
    const float x[3] = {e, v[a], tsw};
    const float vt = swing[a].lookup(0, x, oor);
    tl.v[a] = vt - p.eval(e);
  }
  return tl;
}

float swing_value(const TerminalSwingConfig& c, const GridTable<3>& table, const TerminalTails& tl, int axis,
                  float e, float v, float t, bool* oor) noexcept {
  if (t < static_cast<float>(c.start_s)) return terminal_value(c, tl, axis, e, v, t);
  const float x[3] = {e, v, t};
  return table.lookup(0, x, oor);
}

}  // namespace stride::core::policy
