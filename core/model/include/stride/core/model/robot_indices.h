#pragma once
/// @file
/// Index constants of the 5-body, 14-DoF robot model: generalized coordinates
/// q (nq = 15), generalized speeds u (nu = 14), bodies, actuators.
///
/// This layout is shared 1:1 with the Simbody model in simhost/, so a
/// q or u vector from the simulator is a q or u vector of the core's dynamics.
/// Simbody's own conventions are followed exactly:
///
/// Bodies, in tree order (Simbody MobilizedBodyIndex = body id + 1; 0 is Ground):
///   0 torso        Free mobilizer to Ground
///   1 left thigh   Gimbal at the left hip (child of torso)
///   2 left shank   Pin at the left knee (child of left thigh)
///   3 right thigh  Gimbal at the right hip (child of torso)
///   4 right shank  Pin at the right knee (child of right thigh)
///
/// Free (torso): q = [quaternion w, x, y, z (4); position of the torso frame
///   origin in Ground (3)]; u = [angular velocity of the torso in Ground,
///   expressed in Ground (3); linear velocity of the torso origin in Ground,
///   expressed in Ground (3)]. qdot != u for the quaternion part.
/// Gimbal (hip): body-fixed X-Y-Z Euler angles (R_PT = Rx(q0) Ry(q1) Rz(q2),
///   the hip frame in the torso is axis-aligned with it), u = qdot.
/// Pin (knee): rotation about the joint frame's z axis; the knee's F and M
///   frames are both rotated by Rx(-90 deg), so that joint z is the thigh's +y:
///   a positive knee angle is a pitch about +y (the foot moves backward, -x,
///   i.e. flexion of a forward-facing knee). u = qdot.
///
/// Geometry (values in robot_params.h): world z up, x forward, y left. The
/// torso frame origin is the hip centre (midpoint of the two hip joints); the
/// torso CoM is at +0.38 m z; the hips are at (0, +/-0.10, 0) in the torso
/// frame; each thigh frame has its origin at the hip, the thigh runs 0.45 m
/// along its -z; the shank frame has its origin at the knee, 0.45 m along -z;
/// the point foot is at (0, 0, -0.45) of the shank frame. All zero joint
/// angles and the identity quaternion = standing straight, legs vertical.
///
/// Actuators (12): 8 joint torques then 4 foot torques. The foot torques act
/// between the foot and the ground, only in contact, clamped by the CoP limits
/// |tau_x| <= w_f fz (roll), |tau_y| <= l_f fz (pitch), expressed in Ground.
/// On the robot they are produced by the ankle drives; the model has no ankle
/// DoF (point feet), so the drives' ankle angle readings are not a model state.
///
/// Real-time safe: constants only.

#include <cstddef>

#include "stride/core/legs.h"

namespace stride::core::model {

inline constexpr int kNq = 15;                                         ///< generalized coordinates
inline constexpr int kNu = 14;                                         ///< generalized speeds (= DoF)
inline constexpr int kNumBodies = 5;                                   ///< torso, 2 thighs, 2 shanks
inline constexpr int kNumLegJoints = 8;                                ///< actuated DoF in u (u[6..13])
inline constexpr int kNumFootTorques = 4;                              ///< roll + pitch per foot
inline constexpr int kNumActuators = kNumLegJoints + kNumFootTorques;  ///< 12
/// CAN buses the robot's nodes may be spread over (the fixed bound of every bus list).
inline constexpr int kMaxCanBuses = 8;

// ---- bodies --------------------------------------------------------------
inline constexpr int kBodyTorso = 0;
inline constexpr int kBodyLeftThigh = 1;
inline constexpr int kBodyLeftShank = 2;
inline constexpr int kBodyRightThigh = 3;
inline constexpr int kBodyRightShank = 4;
/// Simbody MobilizedBodyIndex of a core body id (Ground is 0 in Simbody).
constexpr int simbody_index(int body) { return body + 1; }

/// Parent body of each body (-1 = ground).
inline constexpr int kBodyParent[kNumBodies] = {-1, kBodyTorso, kBodyLeftThigh, kBodyTorso, kBodyRightThigh};

// ---- legs ------------------------------------------------------------------
using ::stride::core::Side;  ///< stride/core/legs.h
inline constexpr int kNumLegs = 2;
constexpr int side_index(Side s) { return static_cast<int>(s); }
constexpr Side other(Side s) { return s == Side::kLeft ? Side::kRight : Side::kLeft; }
/// +1 for the left leg (hip at +y), -1 for the right.
constexpr double side_sign(Side s) { return s == Side::kLeft ? 1.0 : -1.0; }

// ---- q (nq = 15) -----------------------------------------------------------
inline constexpr int kQTorsoQuatW = 0;  ///< q[0..3] torso quaternion w, x, y, z (Ground->torso)
inline constexpr int kQTorsoQuat = 0;
inline constexpr int kQTorsoPos = 4;    ///< q[4..6] torso origin (hip centre) in Ground, m
inline constexpr int kQLeftHip = 7;     ///< q[7..9] left hip X, Y, Z Euler angles, rad
inline constexpr int kQLeftKnee = 10;   ///< q[10] left knee, rad
inline constexpr int kQRightHip = 11;   ///< q[11..13] right hip X, Y, Z Euler angles, rad
inline constexpr int kQRightKnee = 14;  ///< q[14] right knee, rad

// ---- u (nu = 14) -----------------------------------------------------------
inline constexpr int kUTorsoAngVel = 0;  ///< u[0..2] torso angular velocity in Ground, rad/s
inline constexpr int kUTorsoLinVel = 3;  ///< u[3..5] torso origin velocity in Ground, m/s
inline constexpr int kULeftHip = 6;      ///< u[6..8] left hip Euler rates, rad/s
inline constexpr int kULeftKnee = 9;     ///< u[9]
inline constexpr int kURightHip = 10;    ///< u[10..12]
inline constexpr int kURightKnee = 13;   ///< u[13]
inline constexpr int kUFirstJoint = 6;   ///< u[6..13] are the 8 actuated leg DoF

constexpr int q_hip(Side s) { return s == Side::kLeft ? kQLeftHip : kQRightHip; }
constexpr int q_knee(Side s) { return s == Side::kLeft ? kQLeftKnee : kQRightKnee; }
constexpr int u_hip(Side s) { return s == Side::kLeft ? kULeftHip : kURightHip; }
constexpr int u_knee(Side s) { return s == Side::kLeft ? kULeftKnee : kURightKnee; }
constexpr int body_thigh(Side s) { return s == Side::kLeft ? kBodyLeftThigh : kBodyRightThigh; }
constexpr int body_shank(Side s) { return s == Side::kLeft ? kBodyLeftShank : kBodyRightShank; }

// ---- actuators (12) --------------------------------------------------------
// Order of the 12 torques the low-level controller outputs (and of the 12
// drives' angle / velocity / torque measurements):
//   0..2  left hip x, y, z     3  left knee
//   4..6  right hip x, y, z    7  right knee
//   8     left foot roll (tau_x, Ground x)    9  left foot pitch (tau_y, Ground y)
//   10    right foot roll                     11 right foot pitch
inline constexpr int kActLeftHipX = 0;
inline constexpr int kActLeftHipY = 1;
inline constexpr int kActLeftHipZ = 2;
inline constexpr int kActLeftKnee = 3;
inline constexpr int kActRightHipX = 4;
inline constexpr int kActRightHipY = 5;
inline constexpr int kActRightHipZ = 6;
inline constexpr int kActRightKnee = 7;
inline constexpr int kActLeftFootRoll = 8;
inline constexpr int kActLeftFootPitch = 9;
inline constexpr int kActRightFootRoll = 10;
inline constexpr int kActRightFootPitch = 11;
/// Actuator i < 8 drives generalized speed u[kUFirstJoint + i].
constexpr int u_of_actuator(int act) { return kUFirstJoint + act; }
constexpr int act_foot_roll(Side s) { return s == Side::kLeft ? kActLeftFootRoll : kActRightFootRoll; }
constexpr int act_foot_pitch(Side s) { return s == Side::kLeft ? kActLeftFootPitch : kActRightFootPitch; }

}  // namespace stride::core::model
