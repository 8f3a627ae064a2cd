#include "stride/dp/owned_table.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace stride::dp {

core::tables::TableView OwnedTable::view() const {
  core::tables::TableView v;
  if (axes.empty() || axes.size() > static_cast<std::size_t>(core::tables::kMaxRank) || fields.empty() ||
      fields.size() > static_cast<std::size_t>(core::tables::kMaxFields)) {
    throw std::runtime_error("OwnedTable::view: rank or field count out of range");
  }
  v.subsystem = subsystem;
  v.v_des_mps = v_des_mps;
  v.rank = static_cast<std::uint8_t>(axes.size());
  v.num_fields = static_cast<std::uint8_t>(fields.size());
  for (std::size_t k = 0; k < axes.size(); ++k) {
    v.axes[k] = core::tables::Axis{static_cast<float>(axes[k].min), static_cast<float>(axes[k].max),
                                   static_cast<std::uint32_t>(axes[k].n)};
  }
  for (std::size_t f = 0; f < fields.size(); ++f) {
    v.fields[f] = core::tables::FieldDesc{core::tables::Quant::kFloat32, 1.0f, 0.0f};
    v.field_data[f] = fields[f].data();
  }
  return v;
}

double OwnedTable::interp(int f, const double* x) const {
  const int r = static_cast<int>(axes.size());
  int i0[core::tables::kMaxRank];
  double fr[core::tables::kMaxRank];
  for (int k = 0; k < r; ++k) {
    const double u = std::clamp((x[k] - axes[k].min) / axes[k].step(), 0.0, axes[k].n - 1.0);
    i0[k] = std::min(static_cast<int>(std::floor(u)), axes[k].n - 2);
    fr[k] = u - i0[k];
  }
  double acc = 0.0;
  for (int corner = 0; corner < (1 << r); ++corner) {
    double w = 1.0;
    std::size_t flat_i = 0;
    for (int k = 0; k < r; ++k) {
      const int bit = (corner >> (r - 1 - k)) & 1;
      w *= bit ? fr[k] : 1.0 - fr[k];
      flat_i = flat_i * axes[k].n + i0[k] + bit;
    }
    if (w != 0.0) acc += w * fields[f][flat_i];
  }
  return acc;
}

}  // namespace stride::dp
