#pragma once
/// @file
/// The Simbody multibody model of the Stride robot (DESIGN.md section 6): a torso
/// on a Free mobilizer, two legs of thigh (Gimbal hip) and shank (Pin knee) with
/// point feet (the nominal robot; RobotModel(BodyConfig, FeetConfig) builds a perturbed
/// one, optionally with rigid feet on ankle joints). No contact and no actuators here: this is the bare
/// rigid-body system that the core's own dynamics (core/model) are cross-checked against with calcM /
/// calcResidualForceIgnoringConstraints / calcStationJacobian. The contact, actuators and stepping live in
/// world.h.
///
/// Including this header includes Simbody: the including target must call
/// stride_simbody_target() (NDEBUG undefined, Simbody issue #701). Linking
/// stride_simhost_model also propagates -UNDEBUG as an INTERFACE option.
///
/// Coordinate convention (the core's dynamics follow it exactly):
/// - Mobilized bodies in tree order: torso (Free to Ground), left thigh (Gimbal),
///   left shank (Pin), right thigh (Gimbal), right shank (Pin).
/// - Free: q = [quaternion w x y z of the torso frame in Ground, position of the torso
///   frame origin (hip centre) in Ground]; u = [angular velocity of the torso in Ground,
///   expressed in Ground (3), linear velocity of the torso origin in Ground (3)].
/// - Gimbal (hip): body-fixed X-Y-Z Euler angles (roll, then pitch about the once-rotated
///   y, then yaw about the twice-rotated z) of the thigh frame relative to the torso
///   frame; u = qdot. A generalised force on each coordinate is exactly the torque of
///   a serial revolute actuator about that axis.
/// - Pin (knee): rotation about the joint frames' z axis; both knee joint frames are
///   rotated by -90 deg about x so that joint z is the segment +y axis (pitch). A
///   positive knee angle swings the foot backwards (flexion).
/// - nq = 15, nu = 14: u[0..2] torso angular, u[3..5] torso linear, u[6..8] left hip
///   (x, y, z), u[9] left knee, u[10..12] right hip, u[13] right knee. q[0..3] quaternion,
///   q[4..6] torso position, q[7..9] left hip, q[10] left knee, q[11..13] right hip,
///   q[14] right knee.
/// - Segment frames: torso origin at the hip centre, axes aligned with Ground when
///   upright (x forward, y left, z up). Hips at (0, +/-kHipHalfWidth_m, 0) of the torso.
///   Thigh frame origin at the hip joint centre, shank frame origin at the knee; each
///   segment extends kThighLength_m / kShankLength_m along its own -z; the point foot is
///   at (0, 0, -kShankLength_m) of the shank. Masses, CoMs (on the segment z axis) and
///   central principal inertias from core/model/include/stride/core/model/robot_params.h.
/// - World z up, gravity -kGravity_mps2 along z.

#include <SimTKcommon.h>
#include <Simbody.h>

#include <array>

#include "stride/simhost/world.h"

namespace stride::simhost {

/// Index of a leg: 0 left (+y), 1 right (-y).
enum class Side : int { kLeft = 0, kRight = 1 };

inline constexpr int kNq = 15;  ///< generalised coordinates
inline constexpr int kNu = 14;  ///< generalised speeds
/// Index of the first u of each mobilizer in the system u vector.
inline constexpr int kUTorso = 0;
inline constexpr int kUHip[2] = {6, 10};
inline constexpr int kUKnee[2] = {9, 13};
/// Index of the first q of each mobilizer in the system q vector.
inline constexpr int kQTorsoQuat = 0;
inline constexpr int kQTorsoPos = 4;
inline constexpr int kQHip[2] = {7, 11};
inline constexpr int kQKnee[2] = {10, 14};

/// Where the point foot is on the shank, in the shank frame [m].
SimTK::Vec3 foot_station_in_shank();
/// Where each hip is on the torso, in the torso frame [m] (side 0 left, 1 right).
SimTK::Vec3 hip_location_in_torso(int side);

/// The robot as a Simbody MultibodySystem with gravity. Non-copyable, non-movable
/// (Simbody handles refer to each other). realizeTopology() has been called by the
/// constructor; use default_state() for a fresh state (standing straight, torso origin
/// at the height that puts the feet on z = 0, all speeds zero).
///
/// Not real-time safe (allocates); build once and reuse.
class RobotModel {
 public:
  /// The nominal robot (core/model's robot_params.h) with point feet.
  RobotModel();
  /// The robot as `body` says (segment masses, CoMs, inertias, lengths, payload);
  /// `feet.model == kRigid` adds a foot body per leg on a Universal ankle (roll about
  /// the shank's x, then pitch about the rotated y; both coordinates in the drive's
  /// sense, F and M frames turned by 180 deg about z) after the five bodies above,
  /// so the first 15 q and 14 u keep the layout above: q[15..18], u[14..17] are the
  /// left roll, left pitch, right roll, right pitch.
  RobotModel(const BodyConfig& body, const FeetConfig& feet);
  RobotModel(const RobotModel&) = delete;
  RobotModel& operator=(const RobotModel&) = delete;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  SimTK::GeneralForceSubsystem forces;
  SimTK::Force::Gravity gravity;  ///< -z, kGravity_mps2; disable with gravity.disable(state)
  SimTK::MobilizedBody::Free torso;
  std::array<SimTK::MobilizedBody::Gimbal, 2> thigh;    ///< [0] left, [1] right
  std::array<SimTK::MobilizedBody::Pin, 2> shank;       ///< [0] left, [1] right
  std::array<SimTK::MobilizedBody::Universal, 2> foot;  ///< rigid feet only
  bool rigid_feet = false;
  /// Foot point (the ankle) in the shank frame, per side [m].
  std::array<SimTK::Vec3, 2> foot_station_S;
  /// Thigh + shank length per side [m].
  std::array<double, 2> leg_length_m{};
  /// CoM of the torso body (with its payload) in the torso frame [m].
  SimTK::Vec3 torso_com_T;

  /// A state realized to Position: upright, legs straight, feet at z = 0 under the hips.
  [[nodiscard]] SimTK::State default_state() const;

  /// Foot point (ankle) position in Ground [m]; the state must be realized to Position.
  [[nodiscard]] SimTK::Vec3 foot_position(const SimTK::State& s, int side) const;
  /// Foot point (ankle) velocity in Ground [m/s]; the state must be realized to Velocity.
  [[nodiscard]] SimTK::Vec3 foot_velocity(const SimTK::State& s, int side) const;
  /// Whole-robot CoM in Ground [m]; realized to Position.
  [[nodiscard]] SimTK::Vec3 com_position(const SimTK::State& s) const;
  /// Whole-robot CoM velocity in Ground [m/s]; realized to Velocity.
  [[nodiscard]] SimTK::Vec3 com_velocity(const SimTK::State& s) const;
  /// Nominal torso CoM station in the torso frame [m] (torso_com_T: this robot's).
  [[nodiscard]] static SimTK::Vec3 torso_com_in_torso();
};

}  // namespace stride::simhost
