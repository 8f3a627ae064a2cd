#pragma once
// Test helper: multilinear interpolation on a core TableView (clamped to the grid).
#include <algorithm>
#include <cmath>

#include "stride/core/tables/blob.h"

namespace stride::test {

inline double table_interp(const core::tables::TableView& t, int f, const double* x) {
  int i0[core::tables::kMaxRank];
  double fr[core::tables::kMaxRank];
  for (int k = 0; k < t.rank; ++k) {
    const auto& a = t.axes[k];
    const double u = std::clamp((x[k] - a.min) / a.step(), 0.0, static_cast<double>(a.n - 1));
    i0[k] = std::min(static_cast<int>(std::floor(u)), static_cast<int>(a.n) - 2);
    fr[k] = u - i0[k];
  }
  double acc = 0.0;
  for (int corner = 0; corner < (1 << t.rank); ++corner) {
    double w = 1.0;
    std::size_t flat = 0;
    for (int k = 0; k < t.rank; ++k) {
      const int bit = (corner >> (t.rank - 1 - k)) & 1;
      w *= bit ? fr[k] : 1.0 - fr[k];
      flat = flat * t.axes[k].n + static_cast<std::size_t>(i0[k] + bit);
    }
    if (w != 0.0) acc += w * core::tables::field_value(t, f, flat);
  }
  return acc;
}

}  // namespace stride::test
