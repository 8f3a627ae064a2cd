#pragma once
/// @file
/// The analytic terminal swing controller (paper IV-A-1). Below `start_s` to
/// touchdown the swing axes leave their tables for the swing DP's terminal
/// problem in continuous time: from shift e = p - target and velocity v0 to
/// e = 0 in T seconds at minimum W6 * integral a^2 + W_v (v_td - v_ref)^2 (W_v < 0:
/// the touchdown velocity a hard constraint; W_v = 0: free). Its cost is a
/// parabola in e, offset per axis (the tails) to meet the table's value at
/// start_s and capped at the swing DP's fall value. Axis 0..2 = x, y
/// (mirrored), z (target 0). Free functions over the config; RT-safe: no heap,
/// no exceptions.

#include <array>

#include "stride/core/policy/fit.h"
#include "stride/core/policy/grid.h"
#include "stride/tables/constants.h"

namespace stride::core::policy {

struct TerminalSwingConfig {
  /// Below this time to touchdown (s) the swing axes use the analytic controller.
  double start_s = 0.03;
  /// W6 diagonal (value units per (m/s^2)^2 s): the swing tables' effort
  /// weights (tables/specs/swing_*.json w_acc).
  std::array<double, 3> effort_weight{2e-3, 2e-3, 1e-3};
  /// Touchdown-velocity cost W_v (v_td - touchdown_velocity_mps)^2 (value units
  /// per (m/s)^2, x y z); set it to the swing tables' w_touchdown_vel for one
  /// model. < 0 (default): the velocity is a hard constraint (the minimum-effort
  /// cubic to touchdown_velocity_mps), the run-time model of the free-velocity tables.
  std::array<double, 3> touchdown_velocity_weight{-1.0, -1.0, -1.0};
  /// Foot velocity at touchdown the controller aims for, or its cost is centred on (m/s, x y z).
  std::array<double, 3> touchdown_velocity_mps{0.0, 0.0, 0.0};
  /// Per axis: only p = target at touchdown (the swing DP's terminal
  /// constraint, paper eq. 35), the touchdown velocity left free (W_v = 0).
  std::array<bool, 3> free_touchdown_velocity{false, false, false};
  /// Cap of the analytic value (value units): the swing DP's absorbing fall
  /// value (tables/specs/swing_*.json fall_value). <= 0: no cap.
  double value_cap = 20.0;
  /// Shortest horizon the controller divides by (s).
  double min_horizon_s = 0.5 * stride::tables::kControlPeriod_s;
};

/// Per-axis value offsets: continuity of the analytic value with the table at start_s.
struct TerminalTails {
  float v[3];
};

/// The cost of the cubic from velocity v0 in T seconds, as a parabola in e.
[[nodiscard]] Parabola terminal_parabola(const TerminalSwingConfig& c, int axis, float v0, float T) noexcept;
/// The cubic's acceleration now, from shift e and velocity v0.
[[nodiscard]] float terminal_accel(const TerminalSwingConfig& c, int axis, float e, float v0,
                                   float T) noexcept;
/// v capped at value_cap (when > 0).
[[nodiscard]] float cap_terminal_value(const TerminalSwingConfig& c, float v) noexcept;
/// The analytic value with its tail, capped.
[[nodiscard]] float terminal_value(const TerminalSwingConfig& c, const TerminalTails& tl, int axis, float e,
                                   float v0, float T) noexcept;
/// The tails for the swing velocities v (x, y mirrored, z) and height pz: x and
/// y meet the table at the analytic vertex, z at the current state.
[[nodiscard]] TerminalTails terminal_tails(const TerminalSwingConfig& c, const GridTable<3> (&swing)[3],
                                           const float (&v)[3], float pz, bool* oor) noexcept;
/// One swing axis' value at shift e: the table, or the analytic value below start_s.
[[nodiscard]] float swing_value(const TerminalSwingConfig& c, const GridTable<3>& table,
                                const TerminalTails& tl, int axis, float e, float v, float t,
                                bool* oor) noexcept;

}  // namespace stride::core::policy
