#pragma once
/// @file
/// An owning, float32 table as the DP generator produces it, in the layout of the
/// core contract (core/tables/table.h): fields field-major, row-major over the
/// axes, LAST axis fastest. view() gives a core TableView on it (float32 fields),
/// so tests and the policy helper can use DP output in-process without a blob.
/// Host code: heap allowed.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "stride/core/tables/table.h"
#include "stride/dp/spec.h"

namespace stride::dp {

struct OwnedTable {
  std::string name;  ///< e.g. "sagittal_single_v0.56"; also the embedded blob name
  core::tables::Subsystem subsystem{};
  float v_des_mps = 0.0f;
  std::vector<AxisSpec> axes;              ///< rank = axes.size(), 1..kMaxRank
  std::vector<std::vector<float>> fields;  ///< fields[f][flat index]
  std::uint64_t spec_hash = 0;
  /// Store every field as float32 even when int16 is asked for (the fit tables: their
  /// curvatures span five decades, int16 would lose the small ones).
  bool store_float32 = false;

  [[nodiscard]] std::size_t num_points() const {
    std::size_t p = 1;
    for (const auto& a : axes) p *= static_cast<std::size_t>(a.n);
    return p;
  }
  /// Flat index of a grid point (idx[k] in [0, axes[k].n)).
  [[nodiscard]] std::size_t flat(const std::array<int, core::tables::kMaxRank>& idx) const {
    std::size_t f = 0;
    for (std::size_t k = 0; k < axes.size(); ++k) f = f * axes[k].n + idx[k];
    return f;
  }
  /// Allocate fields (num_fields) of num_points() zeros.
  void allocate(int num_fields) { fields.assign(num_fields, std::vector<float>(num_points(), 0.0f)); }
  /// A non-owning core view (float32) of this table. Valid while *this lives unchanged.
  [[nodiscard]] core::tables::TableView view() const;
  /// Multilinear interpolation of field f at x (axis units), clamped to the grid.
  [[nodiscard]] double interp(int f, const double* x) const;
};

}  // namespace stride::dp
