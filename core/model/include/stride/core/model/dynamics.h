#pragma once
/// @file
/// Fixed-size rigid-body dynamics of the 5-body, 14-DoF robot (robot_indices.h
/// for the q/u layout, robot_params.h for the numbers): forward kinematics,
/// CoM position/velocity and Jacobian, foot positions, Jacobians and Jdot*u,
/// the joint-space mass matrix (CRBA) and the bias forces (RNEA).
///
/// The equations of motion in these coordinates are
///   M(q) udot + h(q, u) = S^T tau_j + sum_feet (Jp^T f + Jw^T tau_foot)
/// with h = Coriolis/centrifugal + gravity, exactly what Simbody's
/// calcResidualForceIgnoringConstraints returns (with gravity applied) minus
/// M udot. Spatial quantities are world-frame Pluecker vectors at the world
/// origin, angular first ([omega; v_O]); see dynamics.cc.
///
/// Usage (Pinocchio style: immutable Model, per-cycle Data sized at compile
/// time):
///   Model model;             // from robot_params.h
///   Data d;
///   forward_kinematics(model, q, u, d);   // poses, velocities, Jacobians, Jdot*u
///   mass_matrix(model, d);                 // d.M (needs forward_kinematics)
///   bias_forces(model, d);                 // d.h (needs forward_kinematics)
/// Real-time safe: no heap, no exceptions, fixed-size Eigen only.

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stride/core/model/robot_indices.h"
#include "stride/core/model/robot_params.h"

namespace stride::core::model {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using VecQ = Eigen::Matrix<double, kNq, 1>;
using VecU = Eigen::Matrix<double, kNu, 1>;
using MatUU = Eigen::Matrix<double, kNu, kNu>;
using Jac3 = Eigen::Matrix<double, 3, kNu>;
using Jac6 = Eigen::Matrix<double, 6, kNu>;

/// Immutable description of one body: mass, CoM and central inertia in the
/// body frame, and where its joint sits in the parent body frame.
struct BodyParams {
  double mass_kg;
  Vec3 com_B_m;         ///< CoM in the body frame
  Mat3 inertia_B_kgm2;  ///< central inertia, body axes
  Vec3 p_P_joint_m;     ///< joint origin in the parent frame (torso: unused)
};

/// The robot model: five bodies built from robot_params.h. Immutable after
/// construction; constexpr-cheap to build (no heap).
struct Model {
  Model() noexcept;
  std::array<BodyParams, kNumBodies> body;
  double total_mass_kg;
  Vec3 gravity_W_mps2;  ///< (0, 0, -g)
  Vec3 p_shank_foot_m;  ///< point foot in the shank frame
};

/// Per-cycle results. Everything in the world (Ground) frame W.
struct Data {
  VecQ q;  ///< q as given, with the quaternion normalized
  VecU u;
  std::array<Mat3, kNumBodies> R_WB;    ///< body orientation
  std::array<Vec3, kNumBodies> p_WB_m;  ///< body frame origin
  std::array<Vec3, kNumBodies> c_WB_m;  ///< body CoM
  std::array<Vec6, kNumBodies> V_WB;    ///< spatial velocity [omega; v_O] at the world origin
  std::array<Vec6, kNumBodies> A0_WB;   ///< spatial acceleration with udot = 0, no gravity
  Jac6 S;  ///< world-frame motion axis of each generalized speed (Pluecker, at the origin)

  Vec3 com_W_m;         ///< whole-body CoM
  Vec3 comdot_W_mps;    ///< its velocity
  Jac3 J_com;           ///< comdot = J_com u
  Vec3 Jdotu_com_mps2;  ///< CoM acceleration with udot = 0

  std::array<Vec3, kNumLegs> p_W_foot_m;  ///< point feet, [left, right]
  std::array<Vec3, kNumLegs> v_W_foot_mps;
  std::array<Jac3, kNumLegs> J_foot;              ///< foot point velocity = J u (Simbody calcStationJacobian)
  std::array<Jac3, kNumLegs> Jw_shank;            ///< shank (foot) angular velocity = Jw u
  std::array<Vec3, kNumLegs> Jdotu_foot_mps2;     ///< foot point acceleration with udot = 0
  std::array<Vec3, kNumLegs> Jdotu_shank_radps2;  ///< shank angular acceleration with udot = 0

  Vec3 L_com_W;  ///< angular momentum about the CoM, kg m^2/s

  MatUU M;  ///< mass matrix (after mass_matrix())
  VecU h;   ///< bias forces incl. gravity (after bias_forces())
};

/// Forward kinematics and first-order quantities: fills everything in Data
/// except M and h. q's quaternion need not be normalized (it is normalized
/// into d.q). Real-time safe.
void forward_kinematics(const Model& model, const VecQ& q, const VecU& u, Data& d) noexcept;

/// The feet only: fills d.q, d.u, the bodies' R_WB, p_WB_m, S, V_WB and the
/// feet's p_W_foot_m and v_W_foot_mps, by the same operations as
/// forward_kinematics (bit for bit); everything else in `d` is left as it was.
/// About a third of forward_kinematics' work (no Jacobians, CoM, momentum or
/// accelerations). Real-time safe.
void feet_kinematics(const Model& model, const VecQ& q, const VecU& u, Data& d) noexcept;

/// Composite-rigid-body algorithm: d.M. Needs forward_kinematics. Real-time safe.
void mass_matrix(const Model& model, Data& d) noexcept;

/// Recursive Newton-Euler with udot = 0 and gravity: d.h. Needs
/// forward_kinematics. Real-time safe.
void bias_forces(const Model& model, Data& d) noexcept;

/// Full inverse dynamics: tau = M udot + h (RNEA), in the u layout; needs
/// forward_kinematics. Real-time safe.
[[nodiscard]] VecU inverse_dynamics(const Model& model, const Data& d, const VecU& udot) noexcept;

/// Rotation of the hip (Gimbal): Rx(a) Ry(b) Rz(c).
[[nodiscard]] Mat3 gimbal_rotation(double a, double b, double c) noexcept;

}  // namespace stride::core::model
