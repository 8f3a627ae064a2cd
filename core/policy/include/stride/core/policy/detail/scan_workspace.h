#pragma once
/// @file
/// Not API: the table scan's per-cycle scratch (search_scan.cc), declared here
/// only so that CoordinatorWorkspace has a fixed size.

#include <array>
#include <cstdint>

namespace stride::core::policy {

inline constexpr int kMaxScanNodes =
    96;  ///< nodes of a decision (x_td, y_td) or swing shift axis (kTableScan)

namespace detail {

/// Per decision axis (x_td or y_td): the breakpoints of one cycle (they depend
/// on the swing-foot position only) and one t sample's value profiles.
struct ScanAxis {
  int n_u = 0;                                   ///< decision-axis nodes
  int e0 = 0, ne = 0;                            ///< swing e nodes used: e0 .. e0 + ne - 1
  int nb = 0;                                    ///< e-node breakpoints inside the decision range
  std::array<std::uint8_t, kMaxScanNodes> ie{};  ///< per decision node: swing e index - e0
  std::array<float, kMaxScanNodes> fe{};         ///< and fraction
  std::array<std::uint8_t, kMaxScanNodes> bi{};  ///< per breakpoint: swing e index - e0
  std::array<std::uint8_t, kMaxScanNodes> bj{};  ///< decision-axis cell
  std::array<float, kMaxScanNodes> bf{};         ///< and fraction
  std::array<float, kMaxScanNodes> stance{};     ///< V_s (V_r) at the decision nodes, between t nodes
  std::array<float, kMaxScanNodes> bounded{};    ///< the stance row with the reach penalty (x only)
  std::array<float, kMaxScanNodes> swing{};      ///< V_x (V_y) at the swing e nodes e0..
  std::array<int, 2> node_idx{-1, -1};           ///< t nodes of the two cached stance rows
  std::array<std::array<float, kMaxScanNodes>, 2> node_row{};  ///< V_s (V_r) at a t node
};

}  // namespace detail
}  // namespace stride::core::policy
