#pragma once
// The brute-force oracle of proof (a): the minimum over a dense (t_td, x_td,
// y_td) grid of the summed full-table values (Coordinator::full_values: the
// five tables, multilinear, with the analytic terminal swing values below
// TerminalSwing::start_s). x_td enters only V_s + V_x and y_td only V_r + V_y, so
// the 3-D minimum is found exactly as min_t [min_x(...) + min_y(...) + V_z].
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "stride/core/policy/coordinator.h"

namespace stride::test {

struct BruteForce {
  float best = INFINITY, worst = -INFINITY, range = 0.0f;
  float t = 0.0f, x = 0.0f, y = 0.0f;  // mirrored frame
};

inline BruteForce brute_force(const core::policy::Coordinator& c, const core::policy::CoordinatorInputs& in,
                              int nt, int nx, int ny) {
  const auto m = core::policy::Coordinator::mirror(in);
  const int si = in.sagittal_index;
  BruteForce r;
  const float x0 = c.xtd_min(si), x1 = c.xtd_max(si), y0 = c.ytd_min(), y1 = c.ytd_max();
  for (int it = 0; it < nt; ++it) {
    const float t = c.td_min() + (c.td_max() - c.td_min()) * it / (nt - 1);
    float bx = INFINITY, wx = -INFINITY, xb = x0, by = INFINITY, wy = -INFINITY, yb = y0, vz = 0.0f;
    // One full_values call gives V_s + V_x at x and V_r + V_y at y: walk both
    // grids together (the x and y sub-problems are independent).
    for (int i = 0; i < std::max(nx, ny); ++i) {
      const int ix = std::min(i, nx - 1), iy = std::min(i, ny - 1);
      const float x = x0 + (x1 - x0) * ix / (nx - 1);
      const float y = y0 + (y1 - y0) * iy / (ny - 1);
      const auto v = c.full_values(si, m, t, x, y);
      vz = v.swing_z;
      const float px = v.sagittal + v.swing_x;
      if (px < bx) {
        bx = px;
        xb = x;
      }
      wx = std::max(wx, px);
      const float py = v.coronal + v.swing_y;
      if (py < by) {
        by = py;
        yb = y;
      }
      wy = std::max(wy, py);
    }
    const float tot = bx + by + vz;
    if (tot < r.best) {
      r.best = tot;
      r.t = t;
      r.x = xb;
      r.y = yb;
    }
    r.worst = std::max(r.worst, wx + wy + vz);
  }
  r.range = r.worst - r.best;
  return r;
}

/// Accumulates how far the coordinator's decisions are above the brute force.
struct BruteForceStats {
  int n = 0, better = 0, above_01pct = 0;
  double sum_rel = 0.0, max_rel = 0.0, last_excess = 0.0, sum_abs = 0.0, max_abs = 0.0, sum_best = 0.0;
  void add(const core::policy::Coordinator& c, const core::policy::CoordinatorInputs& in,
           const core::policy::CoordinatorOutputs& out, const BruteForce& bf) {
    const auto m = core::policy::Coordinator::mirror(in);
    const float s = in.stance == core::policy::Side::kLeft ? -1.0f : 1.0f;
    const float v = c.full_values(in.sagittal_index, m, static_cast<float>(out.t_decision_s),
                                  static_cast<float>(out.x_td_m), s * static_cast<float>(out.y_td_m))
                        .total();
    last_excess = v - bf.best;
    const double rel = bf.range > 0 ? last_excess / bf.range : 0.0;
    ++n;
    if (last_excess < 0) ++better;
    if (rel > 0.001) ++above_01pct;
    sum_rel += std::max(0.0, rel);
    sum_abs += std::max(0.0, last_excess);
    max_abs = std::max(max_abs, last_excess);
    sum_best += bf.best;
    max_rel = std::max(max_rel, rel);
  }
  [[nodiscard]] std::string summary() const {
    char buf[384];
    std::snprintf(
        buf, sizeof buf,
        "brute force: %d states, excess/range mean %.2e max %.2e, %d above 0.1%%, %d better than the grid; "
        "absolute excess mean %.2e max %.2e (mean optimum %.3f)",
        n, n ? sum_rel / n : 0.0, max_rel, above_01pct, better, n ? sum_abs / n : 0.0, max_abs,
        n ? sum_best / n : 0.0);
    return buf;
  }
};

}  // namespace stride::test
