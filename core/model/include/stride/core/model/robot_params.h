#pragma once
/// @file
/// The robot's physical parameters, in one place, used by the core's rigid-body
/// model and by the Simbody simulator (simhost), so the two cannot drift apart.
///
/// Frames: world z up, x forward, y left. The torso frame is at the hip centre
/// (midpoint of the two hip joints), axes aligned with the world when upright.
/// A leg: hip joint (Simbody Gimbal: body-fixed X-Y-Z Euler angles) at
/// (0, +/-kHipHalfWidth_m, 0) of the torso frame, thigh of length
/// kThighLength_m along -z, knee (Simbody Pin about the thigh's +y: pitch),
/// shank of kShankLength_m along -z ending at a point foot. The full q/u/body/
/// actuator layout (shared 1:1 with simhost) is in robot_indices.h.

#include "stride/tables/constants.h"

namespace stride::core::model {

struct SegmentParams {
  double mass_kg;
  double com_z_m;          ///< CoM along the segment's own z axis from its proximal joint
  double inertia_kgm2[3];  ///< principal moments about the CoM, segment axes (xx, yy, zz)
};

inline constexpr double kHipHalfWidth_m = stride::tables::kHipHalfWidth_m;  ///< hips 0.20 m apart
inline constexpr double kThighLength_m = 0.45;
inline constexpr double kShankLength_m = 0.45;

/// Torso: 50 kg, CoM 0.38 m above the hip centre; a 0.30 x 0.36 x 0.60 m box.
inline constexpr SegmentParams kTorso{50.0, +0.38, {2.04, 1.875, 0.915}};
/// Thigh: 8 kg, CoM at mid-length (0.225 m below the hip), a slender cylinder.
inline constexpr SegmentParams kThigh{8.0, -0.225, {0.14, 0.14, 0.02}};
/// Shank: 6 kg, CoM at mid-length (0.225 m below the knee).
inline constexpr SegmentParams kShank{6.0, -0.225, {0.10, 0.10, 0.012}};

inline constexpr double kTotalMass_kg = kTorso.mass_kg + 2.0 * (kThigh.mass_kg + kShank.mass_kg);
/// Point foot: at (0, 0, -kShankLength_m) of the shank frame.
inline constexpr double kFootPointZ_m = -kShankLength_m;

/// Actuator torque limits (symmetric, |tau| <= limit), the drives' ratings.
inline constexpr double kHipTorqueLimit_Nm = 300.0;  ///< hip roll and pitch
/// Hip yaw (rotation about the thigh): a smaller drive, as in the firmware configuration.
inline constexpr double kHipYawTorqueLimit_Nm = 150.0;
inline constexpr double kKneeTorqueLimit_Nm = 300.0;
/// Foot roll/pitch torques are bounded by the CoP limits (w_f fz, l_f fz) and,
/// as a drive rating, by this value.
inline constexpr double kFootTorqueLimit_Nm = 150.0;

static_assert(kTotalMass_kg == stride::tables::kMass_kg, "robot segments must add up to the DP model's mass");

}  // namespace stride::core::model
