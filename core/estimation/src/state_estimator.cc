#include "stride/core/estimation/state_estimator.h"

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
  const double qn = m.quat_WT[0] * m.quat_WT[0] + m.quat_WT[1] * m.quat_WT[1] +
                    m.quat_WT[2] * m.quat_WT[2] + m.quat_WT[3] * m.quat_WT[3];
  return ok && qn > 0.25;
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
  q[0] = quat.w(); q[1] = quat.x(); q[2] = quat.y(); q[3] = quat.z();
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
  const double dt = std::max(0.0, m.t_s - t_prev_s_);
  t_prev_s_ = m.t_s;

  // 1. Contact with hysteresis.
  std::array<bool, kNumLegs> was = est_.contact;
  for (int l = 0; l < kNumLegs; ++l) {
    const auto li = static_cast<std::size_t>(l);
    const double fz = m.foot_force_W_N[li][2];
    est_.contact[li] = was[li] ? fz > config_.contact_off_N : fz > config_.contact_on_N;
  }

  // 2. Kinematics with the torso at the origin and its linear velocity zero.
  VecQ q = VecQ::Zero();
  VecU u = VecU::Zero();
  Eigen::Quaterniond quat(m.quat_WT[0], m.quat_WT[1], m.quat_WT[2], m.quat_WT[3]);
  quat.normalize();
  q[0] = quat.w(); q[1] = quat.x(); q[2] = quat.y(); q[3] = quat.z();
  const Mat3 R = quat.toRotationMatrix();
  const Vec3 omega_W = R * Vec3(m.omega_T_radps[0], m.omega_T_radps[1], m.omega_T_radps[2]);
  u.segment<3>(kUTorsoAngVel) = omega_W;
  for (int i = 0; i < kNumLegJoints; ++i) {
    q[kQLeftHip + i] = m.joint_pos_rad[static_cast<std::size_t>(i)];
    u[kULeftHip + i] = m.joint_vel_radps[static_cast<std::size_t>(i)];
  }
  feet_kinematics(model_, q, u, data_);  // only the feet are read before step 7's full pass
  const std::array<Vec3, kNumLegs> p_rel = data_.p_W_foot_m;
  const std::array<Vec3, kNumLegs> v_rel = data_.v_W_foot_mps;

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

  // 6. Torso velocity: feet in contact stand still.
  if (n > 0) {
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
