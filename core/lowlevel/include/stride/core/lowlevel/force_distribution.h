#pragma once
/// @file
/// Double-support force distribution (paper Section IV-B, eqs. 36-39): split a
/// desired total ground reaction force f and moment n (about the CoM) over the
/// two point feet, each with a force (3) and a roll/pitch torque (2), under
///   (36) CoP:       |tau_x| <= w_f fz, |tau_y| <= l_f fz   (times cop_margin),
///                   optionally with the corners cut (cop_corner_sum)
///   (37) friction:  |f_x|, |f_y| <= mu fz / sqrt(2)   (inner pyramid of the cone)
///   (38) yaw:       the feet transmit no commanded yaw torque (tau_z = 0), so
///                   |tau_z| <= mu_r fz holds trivially; the yaw moment comes
///                   from the horizontal forces
///   unilateral:     fz >= fz_min
///   optionally the ankle drives' ratings, |M [tau_x; tau_y] + offset| <= limit
///                   per drive (AnkleDriveMap)
/// minimising eq. 39, C = sum_i (f_ix^2 + f_iy^2 + a (tau_ix^2 + tau_iy^2)) / f_iz,
/// whose optimum puts both feet at the same relative CoP offset and the same
/// force direction. The 1/f_iz weights are frozen at the previous iterate
/// (two outer passes, started from the split that puts the CoM on the line
/// between the feet, eqs. 28/29), which makes each pass a strictly convex QP:
///   min  C(x) + k_eq |A x - b|^2 + eps sum_i (f_iz - fbar_iz)^2   s.t.  G x <= g
/// solved exactly by a primal active-set method from a feasible start. The
/// equalities (total force and moment) are a heavy penalty rather than hard:
/// when they cannot be met within the limits the result is the nearest
/// feasible distribution (least-squares in the equality residual) and the
/// status is kInfeasible.
///
/// Frames: everything in Ground; n is about the CoM c; feet are points p_L, p_R.
/// Real-time safe: fixed-size Eigen, no heap, bounded iterations.

#include <array>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stride/core/status.h"
#include "stride/tables/constants.h"

namespace stride::core::lowlevel {

using Vec3 = Eigen::Vector3d;

/// Limits and weights of the distribution. Units in the names.
struct ForceDistributionConfig {
  double mu = stride::tables::kFriction;                          ///< Coulomb friction (cone)
  double foot_half_width_m = stride::tables::kFootHalfWidth_m;    ///< w_f
  double foot_half_length_m = stride::tables::kFootHalfLength_m;  ///< l_f
  double cop_margin = 0.95;                                       ///< use this fraction of the CoP limits
  /// Corners of the sole cut off: |tau_x| / w + |tau_y| / l <= cop_corner_sum fz
  /// (w, l the CoP limits above, with cop_margin): 1 is the diamond on the four
  /// corners' midpoints, >= 2 the whole rectangle (no cut). A rigid sole whose
  /// CoP is planned near a corner stands on that corner alone, and any error in
  /// the real load or moment rolls it over.
  double cop_corner_sum = 2.0;
  double fz_min_N = 40.0;          ///< least normal force per foot (above the estimator's contact_off_N)
  double a_torque_1pm2 = 100.0;    ///< eq. 39 weight a on the foot torques, 1/m^2
  double eps_split_1pN = 1e-4;     ///< regularisation of the vertical split toward fbar
  double k_eq_force_1pN = 1e6;     ///< equality penalty on the force rows, 1/N
  double k_eq_moment_1pNm2 = 1e6;  ///< equality penalty on the moment rows, 1/(N m^2)
  double infeasible_tol_N = 1e-2;  ///< equality residual (N, and N m) above which kInfeasible
};

/// Per-foot contact wrench in Ground at the foot point.
struct FootWrench {
  Vec3 f_W_N = Vec3::Zero();  ///< force of the ground on the foot
  double tau_x_Nm = 0.0;      ///< roll torque of the ground on the foot (Ground x)
  double tau_y_Nm = 0.0;      ///< pitch torque (Ground y)
  /// Yaw torque (Ground z). Not commanded (no yaw drive at a point foot): the
  /// ground's torsional friction gives it, |tau_z| <= mu_r fz (eq. 38). The
  /// DBFC plans with it so that its plan matches a foot that does not spin.
  double tau_z_Nm = 0.0;
};

/// A foot's ankle drive torques (roll, pitch) as a linear function of its
/// ground moment: drive = M [tau_x; tau_y] + offset, bounded by |drive_k| <=
/// limit_Nm[k]. A point foot's drives give the moment's Ground x and y (M = I);
/// real ankles give its components on the joint axes (M from the shank's
/// orientation, offset the planned yaw torque's share). An infinite limit: no row.
struct AnkleDriveMap {
  Eigen::Matrix2d M = Eigen::Matrix2d::Identity();
  Eigen::Vector2d offset_Nm = Eigen::Vector2d::Zero();
  Eigen::Vector2d limit_Nm{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
};

/// Scales the torques (tau_x, tau_y) of w toward zero until the drive torques
/// of map are within its limits (|offset| is taken below half the limit, so
/// zero torque is within them); true if it changed.
bool scale_to_drive_limits(const AnkleDriveMap& map, FootWrench& w) noexcept;

/// The result: [0] left, [1] right, and the achieved total (for diagnostics).
struct ForceDistribution {
  std::array<FootWrench, 2> foot{};
  Vec3 f_total_W_N = Vec3::Zero();       ///< achieved total force
  Vec3 n_total_com_W_Nm = Vec3::Zero();  ///< achieved total moment about the CoM
  double residual_force_N = 0.0;         ///< |f_achieved - f_des|
  double residual_moment_Nm = 0.0;       ///< |n_achieved - n_des|
  int iterations = 0;                    ///< active-set iterations (both passes)
};

/// Distributes f_des (Ground, N) and n_des (about c_W, N m) over the feet at
/// p_W_left, p_W_right. Returns kOk, or kInfeasible with the nearest feasible
/// distribution in out. limit_scale ([0] left) multiplies one foot's friction
/// and CoP limits (in (0, 1]; e.g. a foot whose sensor sees almost no load is
/// given little shear and torque, so the plan does not lean on friction it
/// does not have). torque_cap_load_N ([0] left, N; +inf: none) adds
/// |tau_x| <= cop_margin w_f L and |tau_y| <= cop_margin l_f L with L that
/// load: the CoP limits of the load the foot is known to carry, besides those
/// of the planned normal force (a rigid sole rotates about its edge when its
/// torque exceeds its real load times the lever arm). drives ([0] left; null:
/// none) adds the rows |M_k [tau_x; tau_y] + offset_k| <= limit_k: the ankle
/// drives' ratings (the moment a drive cannot give moves to the other foot or
/// is left unmet). Real-time safe.
[[nodiscard]] Status distribute_forces(
    const ForceDistributionConfig& cfg, const Vec3& f_des_W_N, const Vec3& n_des_com_W_Nm, const Vec3& c_W_m,
    const Vec3& p_W_left_m, const Vec3& p_W_right_m, ForceDistribution& out,
    const std::array<double, 2>& limit_scale = {1.0, 1.0},
    const std::array<double, 2>& torque_cap_load_N = {std::numeric_limits<double>::infinity(),
                                                      std::numeric_limits<double>::infinity()},
    const std::array<AnkleDriveMap, 2>* drives = nullptr) noexcept;

/// Checks a wrench against (36)-(37) and the unilateral bound with a relative
/// tolerance: true when feasible. For tests and supervisors.
[[nodiscard]] bool wrench_feasible(const ForceDistributionConfig& cfg, const FootWrench& w,
                                   double tol = 1e-9) noexcept;

}  // namespace stride::core::lowlevel
