#include "stride/core/estimation/state_estimator.h"

#include <algorithm>
#include <cmath>

namespace stride::core::estimation {

using namespace stride::core::model;

namespace {

bool finite(const Measurements& m) {
  bool ok = std::isfinite(m.t_s);
  for (int i = 0; i < kNumLegJoints; ++i) {
    ok = ok && std::isfinite(m.joint_pos_rad[static_cast<std::size_t>(i)]) &&
         std::isfinite(m.joint_vel_radps[static_cast<std::size_t>(i)]);
  }
  for (double v : m.quat_WT) ok = ok && std::isfinite(v);
  for (double v : m.omega_T_radps) ok = ok && std::isfinite(v);
  for (const auto& f : m.foot_force_W_N)
    for (double v : f) ok = ok && std::isfinite(v);
  const double qn = m.quat_WT[0] * m.quat_WT[0] + m.quat_WT[1] * m.quat_WT[1] + m.quat_WT[2] * m.quat_WT[2] +
                    m.quat_WT[3] * m.quat_WT[3];
  return ok && qn > 0.25;
}

bool finite3(const std::array<double, 3>& a) {
  return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
}

Vec3 v3(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

/// Rotation of a small world-frame rotation vector (exact, Eigen's angle-axis).
Mat3 rot(const Vec3& theta) {
  const double n = theta.norm();
  if (n < 1e-15) return Mat3::Identity();
  return Eigen::AngleAxisd(n, theta / n).toRotationMatrix();
}

}  // namespace

double yaw_of(const Mat3& R) noexcept { return std::atan2(R(1, 0), R(0, 0)); }

StateEstimator::StateEstimator(const Model& model, const EstimatorConfig& config) noexcept
    : model_(model), config_(config) {
  est_.q.setZero();
  est_.q[kQTorsoQuatW] = 1.0;
  est_.u.setZero();
  est_.R_WT.setIdentity();
  est_.p_W_torso_m.setZero();
  est_.v_W_torso_mps.setZero();
  est_.omega_W_torso_radps.setZero();
  est_.com_W_m.setZero();
  est_.comdot_W_mps.setZero();
  est_.c_ics_m.setZero();
  est_.cdot_ics_mps.setZero();
  est_.p_ics_swing_m.setZero();
  est_.v_ics_swing_mps.setZero();
  for (int l = 0; l < kNumLegs; ++l) {
    est_.p_W_foot_m[static_cast<std::size_t>(l)].setZero();
    est_.v_W_foot_mps[static_cast<std::size_t>(l)].setZero();
    anchor_W_m_[static_cast<std::size_t>(l)].setZero();
  }
}

Status StateEstimator::reset(const Measurements& m, double x_W_torso_m, double y_W_torso_m) noexcept {
  if (!finite(m)) return Status::kNonFinite;
  const double fzl = m.foot_force_W_N[0][2], fzr = m.foot_force_W_N[1][2];
  est_.contact[0] = fzl > config_.contact_on_N;
  est_.contact[1] = fzr > config_.contact_on_N;
  est_.stance = fzr > fzl ? Side::kRight : Side::kLeft;
  const int n = (est_.contact[0] ? 1 : 0) + (est_.contact[1] ? 1 : 0);
  est_.phase = n == 2 ? Phase::kDoubleSupport : n == 1 ? Phase::kSingleSupport : Phase::kFlight;
  if (n == 1) est_.stance = est_.contact[0] ? Side::kLeft : Side::kRight;
  // Pose with the torso at the origin, then shift so that the lower of the
  // contact feet (or both feet's mean height, standing) is on z = 0.
  VecQ q = VecQ::Zero();
  Eigen::Quaterniond quat(m.quat_WT[0], m.quat_WT[1], m.quat_WT[2], m.quat_WT[3]);
  quat.normalize();
  if (config_.estimate_tilt_bias) {
    quat = Eigen::Quaterniond(rot(-est_.tilt_bias_W_rad)) * quat;
    quat.normalize();
  }
  q[0] = quat.w();
  q[1] = quat.x();
  q[2] = quat.y();
  q[3] = quat.z();
  for (int i = 0; i < kNumLegJoints; ++i) q[kQLeftHip + i] = m.joint_pos_rad[static_cast<std::size_t>(i)];
  forward_kinematics(model_, q, VecU::Zero(), data_);
  const auto st = static_cast<std::size_t>(side_index(est_.stance));
  est_.p_W_torso_m = Vec3(x_W_torso_m, y_W_torso_m, -data_.p_W_foot_m[st].z());
  est_.v_W_torso_mps.setZero();
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    anchor_W_m_[li] = est_.p_W_torso_m + data_.p_W_foot_m[li];
    anchor_W_m_[li].z() = 0.0;
  }
  // Place the torso so that the stance foot's pin holds exactly.
  est_.p_W_torso_m = anchor_W_m_[st] - data_.p_W_foot_m[st];
  t_transition_s_ = m.t_s;
  t_prev_s_ = m.t_s;
  est_.transitions = 0;
  est_.heading_rad = yaw_of(quat.toRotationMatrix());
  // Filters start from this sample.
  impulse_Ns_.fill(0.0);
  below_s_.fill(0.0);
  est_.fz_filt_N = {fzl, fzr};
  jq_rad_ = m.joint_pos_rad;
  jv_radps_ = m.joint_vel_radps;
  jP_.setZero();
  jP_(0, 0) = config_.joint_pos_sigma_rad * config_.joint_pos_sigma_rad;
  jP_(1, 1) = config_.joint_vel_sigma_radps * config_.joint_vel_sigma_radps;
  x_.head<3>() = est_.p_W_torso_m + quat.toRotationMatrix() * v3(config_.p_T_imu_m);  // the IMU point
  x_.tail<3>().setZero();
  P_.setZero();
  P_.topLeftCorner<3, 3>().diagonal().setConstant(config_.foot_pos_sigma_m * config_.foot_pos_sigma_m);
  P_.bottomRightCorner<3, 3>().diagonal().setConstant(0.01);  // (0.1 m/s)^2: at rest, roughly
  still_s_ = 0.0;  // the tilt-bias estimate (a property of the sensor) survives a reset
  ready_ = true;
  const Status s = update(m);
  est_.transitions = 0;
  t_transition_s_ = m.t_s;
  est_.t_since_transition_s = 0.0;
  return s;
}

Status StateEstimator::update(const Measurements& m) noexcept {
  if (!ready_) return Status::kNotReady;
  if (!finite(m)) return Status::kNonFinite;
  if ((config_.fuse_imu || config_.estimate_tilt_bias) && !finite3(m.acc_T_mps2)) return Status::kNonFinite;
  const double dt = std::max(0.0, m.t_s - t_prev_s_);
  t_prev_s_ = m.t_s;

  // 1. Contact: hysteresis, or the debounced force integral.
  std::array<bool, kNumLegs> was = est_.contact;
  if (config_.debounce_contact) {
    update_contact(m, dt);
  } else {
    for (int l = 0; l < kNumLegs; ++l) {
      const auto li = static_cast<std::size_t>(l);
      const double fz = m.foot_force_W_N[li][2];
      est_.contact[li] = was[li] ? fz > config_.contact_off_N : fz > config_.contact_on_N;
    }
  }

  // The sensed load, filtered (the low level's CoP bound).
  {
    const double a = config_.fz_filter_tau_s > 0.0 ? 1.0 - std::exp(-dt / config_.fz_filter_tau_s) : 1.0;
    for (std::size_t l = 0; l < 2; ++l) est_.fz_filt_N[l] += a * (m.foot_force_W_N[l][2] - est_.fz_filt_N[l]);
  }

  // 2. Kinematics with the torso at the origin and its linear velocity zero.
  VecQ q = VecQ::Zero();
  VecU u = VecU::Zero();
  Eigen::Quaterniond quat(m.quat_WT[0], m.quat_WT[1], m.quat_WT[2], m.quat_WT[3]);
  quat.normalize();
  if (config_.estimate_tilt_bias) {
    update_tilt_bias(m, dt);
    quat = Eigen::Quaterniond(rot(-est_.tilt_bias_W_rad)) * quat;
    quat.normalize();
  }
  q[0] = quat.w();
  q[1] = quat.x();
  q[2] = quat.y();
  q[3] = quat.z();
  const Mat3 R = quat.toRotationMatrix();
  const Vec3 omega_W = R * Vec3(m.omega_T_radps[0], m.omega_T_radps[1], m.omega_T_radps[2]);
  u.segment<3>(kUTorsoAngVel) = omega_W;
  if (config_.filter_joint_vel) filter_joints(m, dt);
  for (int i = 0; i < kNumLegJoints; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    q[kQLeftHip + i] = m.joint_pos_rad[ii];
    u[kULeftHip + i] = config_.filter_joint_vel ? jv_radps_[ii] : m.joint_vel_radps[ii];
  }
  feet_kinematics(model_, q, u, data_);  // only the feet are read before step 7's full pass
  const std::array<Vec3, kNumLegs> p_rel = data_.p_W_foot_m;
  const std::array<Vec3, kNumLegs> v_rel = data_.v_W_foot_mps;

  if (config_.fuse_imu) {
    fuse(m, dt, was, R, omega_W, p_rel, v_rel);
  } else {
    // 3. Torso position from the feet held in contact since the last cycle
    //    (the stance foot if it is one of them).
    const auto st_old = static_cast<std::size_t>(side_index(est_.stance));
    const auto sw_old = static_cast<std::size_t>(side_index(other(est_.stance)));
    if (was[st_old] && est_.contact[st_old]) {
      est_.p_W_torso_m = anchor_W_m_[st_old] - p_rel[st_old];
    } else if (was[sw_old] && est_.contact[sw_old]) {
      est_.p_W_torso_m = anchor_W_m_[sw_old] - p_rel[sw_old];
    } else {
      // Nothing held: dead-reckon (ballistic).
      est_.p_W_torso_m += dt * est_.v_W_torso_mps;
      est_.v_W_torso_mps += dt * model_.gravity_W_mps2;
    }
    // 4. Pin feet that touch down now, on the flat ground.
    for (int l = 0; l < kNumLegs; ++l) {
      const auto li = static_cast<std::size_t>(l);
      if (est_.contact[li] && !was[li]) {
        anchor_W_m_[li] = est_.p_W_torso_m + p_rel[li];
        anchor_W_m_[li].z() = 0.0;
      }
      est_.contact_weight[li] = est_.contact[li] ? 1.0 : 0.0;
    }
  }

  // 5. Stance foot and phase.
  const Side stance_before = est_.stance;
  const Phase phase_before = est_.phase;
  const int n = (est_.contact[0] ? 1 : 0) + (est_.contact[1] ? 1 : 0);
  if (n == 1) {
    est_.stance = est_.contact[0] ? Side::kLeft : Side::kRight;
    est_.phase = Phase::kSingleSupport;
  } else if (n == 2) {
    // The foot that touched down last becomes the stance foot.
    for (int l = 0; l < kNumLegs; ++l) {
      if (!was[static_cast<std::size_t>(l)]) est_.stance = static_cast<Side>(l);
    }
    est_.phase = Phase::kDoubleSupport;
  } else {
    est_.phase = Phase::kFlight;
  }
  if (est_.phase != phase_before || est_.stance != stance_before) {
    t_transition_s_ = m.t_s;
    ++est_.transitions;
    est_.heading_rad = yaw_of(R);
  }
  est_.t_since_transition_s = m.t_s - t_transition_s_;

  // 6. Torso velocity: feet in contact stand still (the fusion has its own).
  if (n > 0 && !config_.fuse_imu) {
    Vec3 v = Vec3::Zero();
    for (int l = 0; l < kNumLegs; ++l) {
      if (est_.contact[static_cast<std::size_t>(l)]) v -= v_rel[static_cast<std::size_t>(l)];
    }
    est_.v_W_torso_mps = v / static_cast<double>(n);
  }

  // 7. The full state and its kinematics.
  q.segment<3>(kQTorsoPos) = est_.p_W_torso_m;
  u.segment<3>(kUTorsoLinVel) = est_.v_W_torso_mps;
  forward_kinematics(model_, q, u, data_);
  est_.q = data_.q;
  est_.u = u;
  est_.R_WT = R;
  est_.omega_W_torso_radps = omega_W;
  est_.com_W_m = data_.com_W_m;
  est_.comdot_W_mps = data_.comdot_W_mps;
  est_.p_W_foot_m = data_.p_W_foot_m;
  est_.v_W_foot_mps = data_.v_W_foot_mps;
  fill_ics();
  return Status::kOk;
}

void StateEstimator::set_tilt_bias(const Vec3& b_W_rad) noexcept {
  if (!std::isfinite(b_W_rad.x()) || !std::isfinite(b_W_rad.y())) return;
  Vec3 b(b_W_rad.x(), b_W_rad.y(), 0.0);
  const double n = b.norm();
  if (n > config_.tilt_bias_max_rad) b *= config_.tilt_bias_max_rad / n;
  est_.tilt_bias_W_rad = b;
  up_W_avg_ = Vec3(b.y(), -b.x(), 1.0).normalized();  // the average that gives b
  up_n_ = std::max(up_n_, 1.0);
}

void StateEstimator::update_contact(const Measurements& m, double dt) noexcept {
  constexpr double kEps_s = 1e-9;  // hold times are multiples of the period
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    const double fz = m.foot_force_W_N[li][2];
    if (est_.contact[li]) {
      below_s_[li] = fz < config_.contact_off_N ? below_s_[li] + dt : 0.0;
      if (below_s_[li] >= config_.contact_off_hold_s - kEps_s) {
        est_.contact[li] = false;
        below_s_[li] = 0.0;
        impulse_Ns_[li] = 0.0;
      }
    } else {
      // Accumulates while loaded above the threshold, drains below it.
      impulse_Ns_[li] = std::max(0.0, impulse_Ns_[li] + dt * (fz - config_.contact_on_N));
      if (impulse_Ns_[li] >= config_.contact_on_impulse_Ns) {
        est_.contact[li] = true;
        impulse_Ns_[li] = 0.0;
        below_s_[li] = 0.0;
      }
    }
  }
}

void StateEstimator::filter_joints(const Measurements& m, double dt) noexcept {
  // Constant velocity, white acceleration; the same dt and noise for every
  // joint, so one covariance and one gain serve all of them.
  Eigen::Matrix2d F;
  F << 1.0, dt, 0.0, 1.0;
  const double sa2 = config_.joint_acc_sigma_radps2 * config_.joint_acc_sigma_radps2;
  Eigen::Matrix2d Q;
  Q << 0.25 * dt * dt * dt * dt, 0.5 * dt * dt * dt, 0.5 * dt * dt * dt, dt * dt;
  jP_ = F * jP_ * F.transpose() + sa2 * Q;
  Eigen::Matrix2d S = jP_;
  S(0, 0) += config_.joint_pos_sigma_rad * config_.joint_pos_sigma_rad;
  S(1, 1) += config_.joint_vel_sigma_radps * config_.joint_vel_sigma_radps;
  const Eigen::Matrix2d K = jP_ * S.inverse();
  jP_ = (Eigen::Matrix2d::Identity() - K) * jP_;
  for (std::size_t i = 0; i < jq_rad_.size(); ++i) {
    const double qp = jq_rad_[i] + dt * jv_radps_[i], vp = jv_radps_[i];
    const double rq = m.joint_pos_rad[i] - qp, rv = m.joint_vel_radps[i] - vp;
    jq_rad_[i] = qp + K(0, 0) * rq + K(0, 1) * rv;
    jv_radps_[i] = vp + K(1, 0) * rq + K(1, 1) * rv;
  }
}

void StateEstimator::update_tilt_bias(const Measurements& m, double dt) noexcept {
  const Vec3 f_T = v3(m.acc_T_mps2), w_T = v3(m.omega_T_radps);
  const double g = model_.gravity_W_mps2.norm();
  const bool still = est_.contact[0] && est_.contact[1] && w_T.norm() < config_.still_rate_radps &&
                     std::fabs(f_T.norm() - g) < config_.still_acc_tol_mps2;
  still_s_ = still ? still_s_ + dt : 0.0;
  if (!still || still_s_ < config_.still_min_s || dt <= 0.0) return;
  Eigen::Quaterniond quat(m.quat_WT[0], m.quat_WT[1], m.quat_WT[2], m.quat_WT[3]);
  quat.normalize();
  // Still: the specific force is -gravity. Through the AHRS attitude it
  // points along B e_z, B the AHRS's world-frame tilt error.
  const Vec3 up_W = quat.toRotationMatrix() * (f_T / f_T.norm());
  up_n_ += 1.0;
  const double alpha = std::max(dt / std::max(config_.tilt_bias_tau_s, dt), 1.0 / up_n_);
  up_W_avg_ = (1.0 - alpha) * up_W_avg_ + alpha * up_W;
  Vec3 theta(-up_W_avg_.y(), up_W_avg_.x(), 0.0);  // B e_z = e_z + theta x e_z
  theta /= std::max(up_W_avg_.norm(), 1e-9);
  const double tn = theta.norm();
  if (tn > config_.tilt_bias_max_rad) theta *= config_.tilt_bias_max_rad / tn;
  est_.tilt_bias_W_rad = theta;
}

void StateEstimator::fuse(const Measurements& m, double dt, const std::array<bool, kNumLegs>& was,
                          const Mat3& R, const Vec3& omega_W, const std::array<Vec3, kNumLegs>& p_rel,
                          const std::array<Vec3, kNumLegs>& v_rel) noexcept {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Mat63 = Eigen::Matrix<double, 6, 3>;
  // The state is the IMU point's: the accelerometer measures its Ground
  // acceleration exactly (no lever-arm terms); the feet's kinematics are
  // carried to it through the lever arm r_W.
  const Vec3 r_W = R * v3(config_.p_T_imu_m);
  const Vec3 w_x_r = omega_W.cross(r_W);
  const Vec3 a_W = R * v3(m.acc_T_mps2) + model_.gravity_W_mps2;
  x_.head<3>() += dt * x_.tail<3>() + 0.5 * dt * dt * a_W;
  x_.tail<3>() += dt * a_W;
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>().diagonal().setConstant(dt);
  const double sa2 = config_.acc_sigma_mps2 * config_.acc_sigma_mps2;
  Mat6 Q = Mat6::Zero();
  Q.topLeftCorner<3, 3>().diagonal().setConstant(0.25 * dt * dt * dt * dt * sa2);
  Q.topRightCorner<3, 3>().diagonal().setConstant(0.5 * dt * dt * dt * sa2);
  Q.bottomLeftCorner<3, 3>().diagonal().setConstant(0.5 * dt * dt * dt * sa2);
  Q.bottomRightCorner<3, 3>().diagonal().setConstant(dt * dt * sa2);
  P_ = F * P_ * F.transpose() + Q;

  // A 3-vector measurement of block b (0: position, 1: velocity) with isotropic noise var.
  auto correct = [&](int b, const Vec3& z, double var) {
    const Mat3 S = P_.block<3, 3>(3 * b, 3 * b) + var * Mat3::Identity();
    const Mat63 K = P_.middleCols<3>(3 * b) * S.inverse();
    x_ += K * (z - x_.segment<3>(3 * b));
    const Mat6 P_old = P_;
    P_ = P_old - K * P_old.middleRows<3>(3 * b);
    P_ = 0.5 * (P_ + P_.transpose());
  };

  const double span_N = std::max(config_.contact_full_N - config_.contact_off_N, 1e-6);
  const double sp2 = config_.foot_pos_sigma_m * config_.foot_pos_sigma_m;
  const double sv2 = config_.foot_vel_sigma_mps * config_.foot_vel_sigma_mps;
  constexpr double kMinWeight = 1e-3;
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    double w = 0.0;
    if (est_.contact[li]) {
      const double wf = std::clamp((m.foot_force_W_N[li][2] - config_.contact_off_N) / span_N, 0.0, 1.0);
      const Vec3 v_meas = w_x_r - v_rel[li];
      const double r = (v_meas - x_.tail<3>()).norm();
      const double ratio = r > config_.slip_vel_mps ? config_.slip_vel_mps / r : 1.0;
      const double ws = ratio * ratio * ratio * ratio;
      w = wf * ws;
      if (w >= kMinWeight) {
        if (was[li]) correct(0, anchor_W_m_[li] - p_rel[li] + r_W, sp2 / w);
        correct(1, v_meas, sv2 / w);
      }
      // A foot that slides carries its pin along (on the ground it stands on).
      if (ws < 0.5 && was[li]) {
        const double z = anchor_W_m_[li].z();
        anchor_W_m_[li] = x_.head<3>() - r_W + p_rel[li];
        anchor_W_m_[li].z() = z;
      }
    }
    est_.contact_weight[li] = w;
  }
  // Pin feet that touch down now, on the flat ground.
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    if (est_.contact[li] && !was[li]) {
      anchor_W_m_[li] = x_.head<3>() - r_W + p_rel[li];
      anchor_W_m_[li].z() = 0.0;
    }
  }
  est_.p_W_torso_m = x_.head<3>() - r_W;
  est_.v_W_torso_mps = x_.tail<3>() - w_x_r;
}

void StateEstimator::fill_ics() noexcept {
  const auto st = static_cast<std::size_t>(side_index(est_.stance));
  const auto sw = static_cast<std::size_t>(side_index(other(est_.stance)));
  est_.mirror = est_.stance == Side::kLeft ? -1.0 : 1.0;
  const double c = std::cos(est_.heading_rad), s = std::sin(est_.heading_rad);
  // World -> heading frame, then mirror y.
  auto to_ics = [&](const Vec3& v) {
    return Vec3(c * v.x() + s * v.y(), est_.mirror * (-s * v.x() + c * v.y()), v.z());
  };
  const Vec3& p_st = est_.p_W_foot_m[st];
  est_.c_ics_m = to_ics(est_.com_W_m - p_st);
  est_.cdot_ics_mps = to_ics(est_.comdot_W_mps - est_.v_W_foot_mps[st]);
  est_.p_ics_swing_m = to_ics(est_.p_W_foot_m[sw] - p_st);
  est_.v_ics_swing_mps = to_ics(est_.v_W_foot_mps[sw] - est_.v_W_foot_mps[st]);
}

}  // namespace stride::core::estimation
