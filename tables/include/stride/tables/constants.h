#pragma once
/// @file
/// The walking model's constants (DESIGN.md section 3), in one place.
/// Used by the DP generator (tools/dp), the coordinator (core/policy) and,
/// through static_asserts, by the robot model (core/model). Units in names.

namespace stride::tables {

inline constexpr double kGravity_mps2 = 9.81;
inline constexpr double kMass_kg = 78.0;                                ///< whole robot
inline constexpr double kLipmHeight_m = 0.95;                           ///< CoM height h, knees slightly bent
inline constexpr double kOmegaSq_1ps2 = kGravity_mps2 / kLipmHeight_m;  ///< omega^2 = g/h

// Foot: point contact with CoP limits |tau_x| <= w_f fz, |tau_y| <= l_f fz (paper eq. 36).
inline constexpr double kFootHalfWidth_m = 0.05;   ///< w_f
inline constexpr double kFootHalfLength_m = 0.10;  ///< l_f
inline constexpr double kFriction = 0.5;           ///< mu (eq. 37)
inline constexpr double kYawFriction_m = 0.05;     ///< mu_r (eq. 38), |tau_z| <= mu_r fz

inline constexpr double kHipHalfWidth_m = 0.10;     ///< w_h
inline constexpr double kDoubleSupport_s = 0.1;     ///< nominal double support
inline constexpr double kSingleSupport_s = 0.4;     ///< nominal single support
inline constexpr double kSwingClearance_m = 0.05;   ///< h_fc
inline constexpr double kDiscountHalfLife_s = 1.4;  ///< 0.9995 per ms (paper IV-A-1)

inline constexpr double kControlRate_Hz = 400.0;
inline constexpr double kControlPeriod_s = 1.0 / kControlRate_Hz;  ///< 2.5 ms

}  // namespace stride::tables
