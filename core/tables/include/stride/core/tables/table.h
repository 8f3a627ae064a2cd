#pragma once
/// @file
/// The in-memory data model of one policy/value table: the contract between the
/// blob loader (core/tables), the DP generator (tools/dp) and the table
/// views / coordinator (core/policy).
///
/// Layout: each field is a separate contiguous array (field-major), row-major
/// over the axes with the LAST axis varying fastest. Axis k has n_k points
/// evenly spaced on [min, max] inclusive. A field is stored either as float32
/// or as int16 with an affine scale: value = offset + scale * raw.
/// A TableView never owns memory: it points into an embedded blob (or into a
/// buffer the DP generator owns). Real-time safe: plain data.

#include <cstddef>
#include <cstdint>

namespace stride::core::tables {

inline constexpr int kMaxRank = 4;
inline constexpr int kMaxFields = 4;

/// Which subsystem table this is. Values are stored in blob headers: never renumber.
enum class Subsystem : std::uint16_t {
  kSagittalSingle = 1,  ///< {c_x, cdot_x, t_td, x_td} -> V, tau_y
  kSagittalDouble = 2,  ///< {c_x, cdot_x, t_t} -> V, tau_y
  kCoronalSingle = 3,   ///< {c_y, cdot_y, t_td, y_td} -> V, tau_x (mirrored frame)
  kCoronalDouble = 4,   ///< {c_y, cdot_y, t_t} -> V, tau_x
  kSwingX = 5,          ///< {p_wx - x_td, pdot_wx, t_td} -> V, pddot_wx
  kSwingY = 6,          ///< {p_wy - y_td, pdot_wy, t_td} -> V, pddot_wy
  kSwingZ = 7,          ///< {p_wz, pdot_wz, t_td} -> V, pddot_wz
  kStandX = 8,          ///< {c_x, cdot_x} -> V, tau_y (origin midway between the feet)
  kStandY = 9,          ///< {c_y, cdot_y} -> V, tau_x
  kFitSagittal = 10,    ///< parabolic fit of V_s over x_td at grid t_td
  kFitCoronal = 11,     ///< parabolic fit of V_r over y_td at grid t_td
  kFitSwingX = 12,      ///< parabolic fit of V_x over its shift
  kFitSwingY = 13,      ///< parabolic fit of V_y over its shift
};

/// Layout of the parabolic-fit tables (kFit*), as read by core/policy
/// (core/policy can also build them from
/// the full tables at start-up with stride::core::policy::build_parabolic_fit):
/// - the fit axis is removed, the other axes keep their order and grids:
///   kFitSagittal {c_x, cdot_x, t_td}, kFitCoronal {c_y, cdot_y, t_td} (fit over
///   the last axis x_td / y_td of the single-support table); kFitSwingX
///   {pdot_wx, t_td}, kFitSwingY {pdot_wy, t_td} (fit over the first axis, the
///   shift e = p_w - x_td);
/// - three fields: 0 = value at the vertex v0, 1 = vertex location (x_td, y_td
///   or e, metres), 2 = curvature a >= 0 (value units per m^2), so that
///   V(u) ~= v0 + a (u - u0)^2. Fitted as in the paper (IV-A-2): vertex at the
///   grid minimum, second difference from one point either side.
enum class Quant : std::uint8_t { kFloat32 = 0, kInt16 = 1 };

/// One grid axis: n >= 2 evenly spaced points on [min, max].
struct Axis {
  float min = 0.0f;
  float max = 0.0f;
  std::uint32_t n = 0;
  [[nodiscard]] constexpr float step() const noexcept {
    return n > 1 ? (max - min) / static_cast<float>(n - 1) : 0.0f;
  }
};

/// How one field is stored: value = offset + scale * raw (raw is int16 or float32;
/// for float32, scale = 1 and offset = 0).
struct FieldDesc {
  Quant quant = Quant::kFloat32;
  float scale = 1.0f;
  float offset = 0.0f;
};

/// A non-owning view of one validated table.
struct TableView {
  Subsystem subsystem{};
  float v_des_mps = 0.0f;       ///< the sagittal tables' desired speed; 0 otherwise
  std::uint8_t rank = 0;        ///< number of axes, 1..kMaxRank
  std::uint8_t num_fields = 0;  ///< 1..kMaxFields; field 0 is the value function
  Axis axes[kMaxRank]{};
  FieldDesc fields[kMaxFields]{};
  const void* field_data[kMaxFields]{};  ///< each points at num_points() raw elements

  [[nodiscard]] constexpr std::size_t num_points() const noexcept {
    std::size_t p = 1;
    for (int k = 0; k < rank; ++k) p *= axes[k].n;
    return p;
  }
};

}  // namespace stride::core::tables
