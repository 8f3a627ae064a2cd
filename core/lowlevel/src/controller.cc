#include "stride/core/lowlevel/controller.h"

#include <algorithm>
#include <limits>

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace stride::core::lowlevel {

using namespace stride::core::model;

namespace {

double clamp(double v, double lim) { return std::min(std::max(v, -lim), lim); }

// Clamps one wrench onto (36)-(37) and the unilateral bound, the torques also
// onto the CoP limits of the load cap_load_N; true if it changed.
bool clamp_wrench(const ForceDistributionConfig& cfg, FootWrench& w,
                  double cap_load_N = std::numeric_limits<double>::infinity()) {
  const FootWrench in = w;
  const double fz = std::max(w.f_W_N.z(), cfg.fz_min_N);
  const double mu = cfg.mu / std::sqrt(2.0);
  const double L = std::min(fz, std::max(cap_load_N, 0.0));
  w.f_W_N = Vec3(clamp(w.f_W_N.x(), mu * fz), clamp(w.f_W_N.y(), mu * fz), fz);
  const double wf = cfg.cop_margin * cfg.foot_half_width_m, lf = cfg.cop_margin * cfg.foot_half_length_m;
  w.tau_x_Nm = clamp(w.tau_x_Nm, wf * L);
  w.tau_y_Nm = clamp(w.tau_y_Nm, lf * L);
  // The sole's corners cut (cop_corner_sum): both torques shrunk alike.
  const double sum = std::abs(w.tau_x_Nm) / wf + std::abs(w.tau_y_Nm) / lf;
  if (cfg.cop_corner_sum < 2.0 && sum > cfg.cop_corner_sum * L) {
    const double shrink = cfg.cop_corner_sum * L / sum;
    w.tau_x_Nm *= shrink;
    w.tau_y_Nm *= shrink;
  }
  const double tol = 1e-9 * std::max(1.0, std::abs(fz));
  return (w.f_W_N - in.f_W_N).norm() > tol || std::abs(w.tau_x_Nm - in.tau_x_Nm) > tol ||
         std::abs(w.tau_y_Nm - in.tau_y_Nm) > tol;
}

// The drive torques of leg l's ankle for a ground moment (tau_x, tau_y, tau_z):
// a point foot's drives give its Ground x and y; real ankles (ankle_joint_axes)
// its components on the joint axes. A massless foot: the ground moment tau_g and
// the joint's (the drives' along the axes a_r, a_p, the cross's constraint
// along a_r x a_p) sum to zero, so drive k gives -a_k . tau_g. The axes in the
// positive drive sense, as in the level-sole targets: R_W_foot = R_W_shank
// Rx(-q_roll) Ry(-q_pitch), a_r = -R_WS x, a_p = -R_WS Rx(-q_roll) y.
AnkleDriveMap ankle_drive_map(const LowLevelConfig& cfg, const Data& data, const LowLevelCommand& cmd, int l,
                              double tau_z_Nm) {
  AnkleDriveMap m;
  if (cfg.ankle_drive_bound) m.limit_Nm = {cfg.foot_roll_tau_max_Nm, cfg.foot_pitch_tau_max_Nm};
  if (!cfg.ankle_joint_axes) return m;
  const auto li = static_cast<std::size_t>(l);
  const Mat3& R_WS = data.R_WB[static_cast<std::size_t>(body_shank(static_cast<Side>(l)))];
  const double qr = cmd.ankle_q_rad[2 * li];
  const Vec3 a_r = -(R_WS * Vec3::UnitX());
  const Vec3 a_p = -(R_WS * Vec3(0.0, std::cos(qr), -std::sin(qr)));
  m.M << -a_r.x(), -a_r.y(), -a_p.x(), -a_p.y();
  m.offset_Nm = {-a_r.z() * tau_z_Nm, -a_p.z() * tau_z_Nm};
  return m;
}

}  // namespace

VecU contact_generalized_force(const Data& data, const std::array<bool, 2>& contact,
                               const std::array<FootWrench, 2>& wrench) noexcept {
  VecU g = VecU::Zero();
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    if (!contact[li]) continue;
    g += data.J_foot[li].transpose() * wrench[li].f_W_N;
    g += data.Jw_shank[li].row(0).transpose() * wrench[li].tau_x_Nm;
    g += data.Jw_shank[li].row(1).transpose() * wrench[li].tau_y_Nm;
    g += data.Jw_shank[li].row(2).transpose() * wrench[li].tau_z_Nm;
  }
  return g;
}

double dbfc_solve(const Model& model, const Data& data, const DbfcWeights& w,
                  const std::array<bool, 2>& contact, const std::array<FootWrench, 2>& wrench,
                  const Vec3& pddot_swing_W, const Vec3& alpha_torso_W, VecU& udot,
                  Eigen::Matrix<double, kNumLegJoints, 1>& tau_j, std::array<double, 2>* tau_z_Nm) noexcept {
  // Unknowns x = [udot (14); tau_z of the left and right foot (2)]. The yaw
  // torques are the ground's torsional friction: not commanded, but the plan
  // must include them, or a stance foot that does not spin (and the leg twist
  // it fixes) is inconsistent with the dynamics. Given wrench[].tau_z_Nm is ignored.
  constexpr int kN = kNu + 2;
  using MatN = Eigen::Matrix<double, kN, kN>;
  using VecN = Eigen::Matrix<double, kN, 1>;
  std::array<FootWrench, 2> wr = wrench;
  wr[0].tau_z_Nm = wr[1].tau_z_Nm = 0.0;
  const VecU gc = contact_generalized_force(data, contact, wr);
  const VecU r_dyn = gc - data.h;  // M udot - Jz^T tau_z = r_dyn + S^T tau_j
  const double inv_m = 1.0 / model.total_mass_kg;
  // Dynamics rows as functions of x: D x = M udot - sum_i Jz_i^T tau_z_i.
  Eigen::Matrix<double, kNu, kN> D;
  D.leftCols<kNu>() = data.M;
  for (int l = 0; l < kNumLegs; ++l)
    D.col(kNu + l) = -data.Jw_shank[static_cast<std::size_t>(l)].row(2).transpose();

  MatN H = MatN::Zero();
  VecN b = VecN::Zero();
  // Base rows (unactuated): (D x)_B = r_B, scaled by 1/m.
  {
    const Eigen::Matrix<double, 6, kN> A = D.topRows<6>() * inv_m;
    const Eigen::Matrix<double, 6, 1> r = r_dyn.head<6>() * inv_m;
    H.noalias() += w.base * A.transpose() * A;
    b.noalias() += w.base * A.transpose() * r;
  }
  // Torque regulariser: tau_j = (D x)_J - r_J.
  {
    const Eigen::Matrix<double, kNumLegJoints, kN> A = D.bottomRows<kNumLegJoints>();
    const Eigen::Matrix<double, kNumLegJoints, 1> r = r_dyn.tail<kNumLegJoints>();
    H.noalias() += w.eps_tau * A.transpose() * A;
    b.noalias() += w.eps_tau * A.transpose() * r;
  }
  // Feet.
  const int n_contact = (contact[0] ? 1 : 0) + (contact[1] ? 1 : 0);
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    const Jac3& J = data.J_foot[li];
    if (contact[li]) {
      const Vec3 r = -data.Jdotu_foot_mps2[li];
      H.topLeftCorner<kNu, kNu>().noalias() += w.stance * J.transpose() * J;
      b.head<kNu>().noalias() += w.stance * J.transpose() * r;
      // The foot does not spin about the vertical (torsional friction holds it).
      const Eigen::Matrix<double, 1, kNu> Jz = data.Jw_shank[li].row(2);
      H.topLeftCorner<kNu, kNu>().noalias() += w.stance * Jz.transpose() * Jz;
      b.head<kNu>().noalias() += w.stance * Jz.transpose() * (-data.Jdotu_shank_radps2[li].z());
      H(kNu + l, kNu + l) += w.eps_tau_z;
    } else {
      H(kNu + l, kNu + l) += w.base;  // no contact, no yaw torque
      if (n_contact == 1) {
        const Vec3 r = pddot_swing_W - data.Jdotu_foot_mps2[li];
        H.topLeftCorner<kNu, kNu>().noalias() += w.swing * J.transpose() * J;
        b.head<kNu>().noalias() += w.swing * J.transpose() * r;
      }
    }
  }
  // Torso angular acceleration: udot[0..2] in these coordinates.
  for (int i = 0; i < 3; ++i) {
    H(kUTorsoAngVel + i, kUTorsoAngVel + i) += w.torso;
    b(kUTorsoAngVel + i) += w.torso * alpha_torso_W[i];
  }
  // Joint accelerations toward joint damping (only the null space feels it).
  for (int i = kUFirstJoint; i < kNu; ++i) {
    H(i, i) += w.eps_udot;
    b(i) += w.eps_udot * (-w.d_null_1ps * data.u[i]);
  }
  // The hip yaws, toward zero: a swing leg's twist about its hip-foot line is
  // not set by the foot task, and damping alone lets it drift.
  for (int l = 0; l < kNumLegs; ++l) {
    const Side s = static_cast<Side>(l);
    const int iu = u_hip(s) + 2, iq = q_hip(s) + 2;
    H(iu, iu) += w.yaw_posture;
    b(iu) += w.yaw_posture * (-w.kp_yaw_posture_1ps2 * data.q[iq] - w.kd_yaw_posture_1ps * data.u[iu]);
  }
  const Eigen::LLT<MatN> llt(H);
  const VecN x = llt.solve(b);
  udot = x.head<kNu>();
  if (tau_z_Nm != nullptr) *tau_z_Nm = {x(kNu), x(kNu + 1)};
  const VecU Dx = D * x;
  tau_j = Dx.tail<kNumLegJoints>() - r_dyn.tail<kNumLegJoints>();
  return (Dx.head<6>() - r_dyn.head<6>()).norm();
}

LowLevelController::LowLevelController(const Model& model, const LowLevelConfig& config) noexcept
    : model_(model), config_(config) {}

void LowLevelController::reset() noexcept {
  swing_int_.setZero();
  prev_swing_v_.setZero();
  prev_swing_des_.setZero();
  have_prev_ = false;
  last_transitions_ = -1;
  lifted_ = {false, false};
  ankle_des_valid_ = {false, false};
  tau_z_prev_Nm_ = {0.0, 0.0};
}

Status LowLevelController::step(const estimation::Estimate& est, Data& data, const LowLevelCommand& cmd,
                                double dt_s, LowLevelOutput& out) noexcept {
  out = LowLevelOutput{};
  mass_matrix(model_, data);
  bias_forces(model_, data);
  const double m = model_.total_mass_kg;
  const double g = -model_.gravity_W_mps2.z();

  // 1. PD on the CoM height and the torso attitude.
  const double cz_dd = config_.kp_height_1ps2 * (config_.height_m - est.c_ics_m.z()) -
                       config_.kd_height_1ps * est.cdot_ics_mps.z();
  const Vec3 cddot(cmd.cddot_x_des_mps2, cmd.cddot_y_des_mps2, cz_dd);
  out.f_des_W_N = m * (cddot + Vec3(0, 0, g));
  const Mat3 R_des = Eigen::AngleAxisd(cmd.torso_yaw_des_rad, Vec3::UnitZ()).toRotationMatrix();
  const Eigen::AngleAxisd err(R_des * est.R_WT.transpose());
  const Vec3 e = err.angle() * err.axis();
  const Vec3& omega = est.omega_W_torso_radps;
  out.n_des_com_W_Nm = config_.kp_torso_Nmprad * e - config_.kd_torso_Nmsprad * omega;
  out.n_des_com_W_Nm.z() = clamp(out.n_des_com_W_Nm.z(), config_.yaw_moment_limit_Nm);
  const Vec3 alpha_des = config_.kp_torso_accel_1ps2 * e - config_.kd_torso_accel_1ps * omega;

  // 2. Contact wrenches.
  std::array<bool, 2> contact{};
  for (std::size_t l = 0; l < 2; ++l) {
    if (cmd.lift[l]) {
      lifted_[l] = true;
    } else if (est.contact[l]) {
      lifted_[l] = false;  // loaded again (touchdown) and no longer lifted
    }
    const bool hold = config_.hold_unlifted_feet && !lifted_[l] && !est.contact[l];
    contact[l] = !cmd.lift[l] && (est.contact[l] || hold);
    out.held[l] = hold;
  }
  out.contact = contact;
  const int n_contact = (contact[0] ? 1 : 0) + (contact[1] ? 1 : 0);
  std::array<double, 2> cap_load = {std::numeric_limits<double>::infinity(),
                                    std::numeric_limits<double>::infinity()};
  if (config_.cop_sensed_load) {
    for (std::size_t l = 0; l < 2; ++l)
      cap_load[l] = std::max(config_.cop_sensed_load_frac * est.fz_filt_N[l], 0.0);
  }
  // The drives' ratings, with last cycle's planned yaw torque (the DBFC plans
  // this cycle's after the wrenches).
  std::array<AnkleDriveMap, 2> drives{};
  if (config_.ankle_drive_bound) {
    for (int l = 0; l < kNumLegs; ++l)
      drives[static_cast<std::size_t>(l)] =
          ankle_drive_map(config_, data, cmd, l, tau_z_prev_Nm_[static_cast<std::size_t>(l)]);
  }
  const std::array<AnkleDriveMap, 2>* drive_rows = config_.ankle_drive_bound ? &drives : nullptr;
  Status status = Status::kOk;
  if (n_contact == 2) {
    ForceDistribution dist;
    const std::array<double, 2> scale = {out.held[0] ? config_.held_limit_scale : 1.0,
                                         out.held[1] ? config_.held_limit_scale : 1.0};
    const Status s =
        distribute_forces(config_.distribution, out.f_des_W_N, out.n_des_com_W_Nm, data.com_W_m,
                          data.p_W_foot_m[0], data.p_W_foot_m[1], dist, scale, cap_load, drive_rows);
    if (s == Status::kNonFinite) return Status::kNonFinite;
    out.wrench = dist.foot;
    out.force_infeasible = s == Status::kInfeasible;
  } else if (n_contact == 1) {
    const auto st = static_cast<std::size_t>(contact[0] ? 0 : 1);
    FootWrench& w = out.wrench[st];
    w.f_W_N = out.f_des_W_N;
    const Vec3 tau = out.n_des_com_W_Nm - (data.p_W_foot_m[st] - data.com_W_m).cross(out.f_des_W_N);
    w.tau_x_Nm = tau.x();
    w.tau_y_Nm = tau.y();
    // tau.z is not commanded (point feet): the DBFC plans the ground's torsional friction.
    out.force_infeasible = clamp_wrench(config_.distribution, w, cap_load[st]);
    if (drive_rows != nullptr)
      out.force_infeasible = scale_to_drive_limits(drives[st], w) || out.force_infeasible;
    const double priority = config_.attitude_priority * std::clamp(cmd.attitude_priority_scale, 0.0, 1.0);
    if (out.force_infeasible && priority > 0.0) {
      // Moment about the CoM of the clamped wrench = n_des (x, y):
      //   n_x = r_y f_z - r_z f_y + tau_x,  n_y = r_z f_x - r_x f_z + tau_y,  r = p - c.
      const Vec3 r = data.p_W_foot_m[st] - data.com_W_m;
      if (r.z() < -0.3) {
        const double fz = w.f_W_N.z();
        const double fx = (out.n_des_com_W_Nm.y() - w.tau_y_Nm + r.x() * fz) / r.z();
        const double fy = (r.y() * fz + w.tau_x_Nm - out.n_des_com_W_Nm.x()) / r.z();
        const double a = std::min(priority, 1.0);
        w.f_W_N.x() += a * (fx - w.f_W_N.x());
        w.f_W_N.y() += a * (fy - w.f_W_N.y());
        clamp_wrench(config_.distribution, w, cap_load[st]);  // friction
      }
    }
  } else {
    out.force_infeasible = true;  // flight: no wrench can be applied
  }
  if (out.force_infeasible) status = Status::kInfeasible;

  // 4. Swing integrator (eq. 41), reset at every transition.
  Vec3 pddot_swing = Vec3::Zero();
  if (n_contact == 1) {
    const auto sw = static_cast<std::size_t>(contact[0] ? 1 : 0);
    const Vec3 v = est.v_W_foot_mps[sw];
    if (est.transitions != last_transitions_ || !have_prev_) {
      swing_int_.setZero();
    } else if (dt_s > 0.0) {
      const Vec3 a_meas = (v - prev_swing_v_) / dt_s;
      swing_int_ += config_.ki_swing_1ps * (prev_swing_des_ - a_meas) * dt_s;
      for (int i = 0; i < 3; ++i) swing_int_[i] = clamp(swing_int_[i], config_.swing_int_limit_mps2);
    }
    prev_swing_v_ = v;
    prev_swing_des_ = cmd.pddot_swing_des_W_mps2;
    have_prev_ = true;
    pddot_swing = cmd.pddot_swing_des_W_mps2 + swing_int_;
  } else {
    swing_int_.setZero();
    have_prev_ = false;
  }
  last_transitions_ = est.transitions;
  out.swing_int_mps2 = swing_int_;

  // 3. DBFC.
  Eigen::Matrix<double, kNumLegJoints, 1> tau_j;
  std::array<double, 2> tau_z{};
  out.base_residual_N = dbfc_solve(model_, data, config_.weights, contact, out.wrench, pddot_swing, alpha_des,
                                   out.udot_planned, tau_j, &tau_z);
  for (std::size_t l = 0; l < 2; ++l) {
    out.wrench[l].tau_z_Nm = tau_z[l];
    const double lim = stride::tables::kYawFriction_m * std::max(out.wrench[l].f_W_N.z(), 0.0);
    if (contact[l] && std::abs(tau_z[l]) > lim) out.yaw_slip_risk = true;
  }

  // 5. Torque limits.
  for (int i = 0; i < kNumLegJoints; ++i) {
    const bool knee = (i == kActLeftKnee || i == kActRightKnee);
    const bool yaw = (i == kActLeftHipZ || i == kActRightHipZ);
    const double lim = knee ? kKneeTorqueLimit_Nm : (yaw ? kHipYawTorqueLimit_Nm : kHipTorqueLimit_Nm);
    const double t = clamp(tau_j[i], lim);
    out.torque_saturated = out.torque_saturated || t != tau_j[i];
    out.tau_Nm[static_cast<std::size_t>(i)] = t;
  }
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    const Side s = static_cast<Side>(l);
    // The drives' torques for the planned ground moment, with this cycle's yaw torque.
    const AnkleDriveMap map = ankle_drive_map(config_, data, cmd, l, out.wrench[li].tau_z_Nm);
    const Eigen::Vector2d drive =
        map.M * Eigen::Vector2d(out.wrench[li].tau_x_Nm, out.wrench[li].tau_y_Nm) + map.offset_Nm;
    const double tx_drive = drive.x(), ty_drive = drive.y();
    tau_z_prev_Nm_[li] = contact[li] ? out.wrench[li].tau_z_Nm : 0.0;
    const double lim_r = std::min(map.limit_Nm(0), kFootTorqueLimit_Nm);
    const double lim_p = std::min(map.limit_Nm(1), kFootTorqueLimit_Nm);
    const double tx = contact[li] ? clamp(tx_drive, lim_r) : 0.0;
    const double ty = contact[li] ? clamp(ty_drive, lim_p) : 0.0;
    out.torque_saturated = out.torque_saturated || (contact[li] && (tx != tx_drive || ty != ty_drive));
    out.tau_Nm[static_cast<std::size_t>(act_foot_roll(s))] = tx;
    out.tau_Nm[static_cast<std::size_t>(act_foot_pitch(s))] = ty;
    if (!config_.swing_ankle_hold || contact[li]) {
      ankle_des_valid_[li] = false;
      continue;
    }
    // Level sole: R_W_foot = R_W_shank Rx(-q_roll) Ry(-q_pitch) (the ankle's
    // universal joint, mounted turned half a turn about z) must keep z up, so
    // with n = R_W_shank^T z: q_roll = atan2(n_y, n_z), q_pitch = -asin(n_x).
    const Vec3 n = data.R_WB[static_cast<std::size_t>(body_shank(s))].transpose() * Vec3::UnitZ();
    const std::array<double, 2> q_des = {std::atan2(n.y(), n.z()), -std::asin(std::clamp(n.x(), -1.0, 1.0))};
    for (std::size_t k = 0; k < 2; ++k) {
      const std::size_t a = 2 * li + k;
      const double qd_des =
          ankle_des_valid_[li] && dt_s > 0.0 ? (q_des[k] - ankle_des_prev_rad_[a]) / dt_s : 0.0;
      ankle_des_prev_rad_[a] = q_des[k];
      const double t = config_.swing_ankle_kp_Nm_per_rad * (q_des[k] - cmd.ankle_q_rad[a]) +
                       config_.swing_ankle_kd_Nms_per_rad * (qd_des - cmd.ankle_qd_radps[a]);
      const double lim = std::min(config_.swing_ankle_tau_max_Nm, kFootTorqueLimit_Nm);
      out.tau_Nm[static_cast<std::size_t>(k == 0 ? act_foot_roll(s) : act_foot_pitch(s))] = clamp(t, lim);
    }
    ankle_des_valid_[li] = true;
  }
  for (double t : out.tau_Nm) {
    if (!std::isfinite(t)) {
      out.tau_Nm.fill(0.0);
      return Status::kNonFinite;
    }
  }
  if (status == Status::kOk && out.torque_saturated) status = Status::kOutOfRange;
  return status;
}

}  // namespace stride::core::lowlevel
