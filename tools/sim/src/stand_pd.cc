#include "stride/sim/stand_pd.h"

#include <algorithm>
#include <cmath>

#include "stride/core/model/robot_indices.h"
#include "stride/core/model/robot_params.h"
#include "stride/tables/constants.h"

namespace stride::sim {

namespace cm = stride::core::model;

namespace {
constexpr double zc_torso() { return cm::kTorso.com_z_m; }
}  // namespace

std::array<double, 12> stand_pd(const firmware::Measurements& m, const StandPdGains& g) {
  std::array<double, 12> tau{};
  for (int side = 0; side < 2; ++side) {
    const int base = side == 0 ? cm::kActLeftHipX : cm::kActRightHipX;
    const double q_ref[4] = {0.0, -g.knee_rad / 2.0, 0.0, g.knee_rad};
    for (int a = 0; a < 4; ++a) {
      const int j = base + a;
      const bool yaw = a == 2;
      const double kp = yaw ? g.kp_yaw_Nmprad : g.kp_Nmprad, kd = yaw ? g.kd_yaw_Nmsprad : g.kd_Nmsprad;
      tau[j] = kp * (q_ref[a] - m.q_rad[j]) - kd * m.qd_radps[j];
    }
  }
  // Torso tilt from the IMU quaternion (w, x, y, z): torso z axis in the world,
  // z_W = (2(xz + wy), 2(yz - wx), ...): pitch ~ asin(z_W.x), roll ~ asin(-z_W.y).
  const auto& q = m.imu_quat_wxyz;
  const double pitch = std::asin(std::clamp(2.0 * (q[1] * q[3] + q[0] * q[2]), -1.0, 1.0));
  const double roll = std::asin(std::clamp(-2.0 * (q[2] * q[3] - q[0] * q[1]), -1.0, 1.0));
  const auto& w = m.imu_gyro_radps;  // torso frame ~ world for small tilts
  // Sagittal CoM offset over the feet from planar kinematics (average of both legs):
  // absolute thigh pitch a_t = pitch + hip_y, shank a_s = a_t + knee; a segment of
  // length L at absolute pitch a spans (L sin a) forward going up from its lower end.
  double cx = 0.0, cxd = 0.0;
  const double mT = cm::kTorso.mass_kg, mH = cm::kThigh.mass_kg, mS = cm::kShank.mass_kg;
  const double L = cm::kThighLength_m;  // = shank length
  for (int side = 0; side < 2; ++side) {
    const int base = side == 0 ? cm::kActLeftHipX : cm::kActRightHipX;
    const double a_t = pitch + m.q_rad[base + 1];
    const double a_s = a_t + m.q_rad[base + 3];
    const double ad_t = w[1] + m.qd_radps[base + 1];
    const double ad_s = ad_t + m.qd_radps[base + 3];
    // Each leg carries half the torso in this average.
    const double x_knee = L * std::sin(a_s), x_hip = x_knee + L * std::sin(a_t);
    const double xd_knee = L * std::cos(a_s) * ad_s, xd_hip = xd_knee + L * std::cos(a_t) * ad_t;
    const double zc = cm::kTorso.com_z_m;
    cx += 0.5 * mT * (x_hip + zc * std::sin(pitch)) + mH * (x_knee + 0.5 * L * std::sin(a_t)) +
          mS * 0.5 * L * std::sin(a_s);
    cxd += 0.5 * mT * (xd_hip + zc * std::cos(pitch) * w[1]) +
           mH * (xd_knee + 0.5 * L * std::cos(a_t) * ad_t) + mS * 0.5 * L * std::cos(a_s) * ad_s;
  }
  cx /= cm::kTotalMass_kg;
  cxd /= cm::kTotalMass_kg;
  const double mg = cm::kTotalMass_kg * stride::tables::kGravity_mps2;
  // A positive tau_y accelerates the CoM forward: push it back over the feet.
  const double ty = -(g.k_com_x * mg * cx + g.d_com_x * mg * cxd);
  // Coronal: absolute leg roll a = roll + hip_x (a positive roll moves the top to -y);
  // CoM y over the feet midpoint ~ -(legs + torso) lever * sin(a), as a whole-body lean.
  double a = 0.0, ad = 0.0;
  for (int side = 0; side < 2; ++side) {
    const int base = side == 0 ? cm::kActLeftHipX : cm::kActRightHipX;
    a += 0.5 * (roll + m.q_rad[base]);
    ad += 0.5 * (w[0] + m.qd_radps[base]);
  }
  const double lever_m = 0.9 * std::cos(0.5 * g.knee_rad);
  const double cy = -lever_m * std::sin(a) - (mT / cm::kTotalMass_kg) * zc_torso() * std::sin(roll);
  const double cyd =
      -lever_m * std::cos(a) * ad - (mT / cm::kTotalMass_kg) * zc_torso() * std::cos(roll) * w[0];
  // A positive tau_x accelerates the CoM toward -y; torso roll damping on top.
  const double tx = g.k_com_y * mg * cy + g.d_com_y * mg * cyd - g.kd_tilt_Nmsprad * w[0];
  tau[cm::kActLeftFootPitch] = tau[cm::kActRightFootPitch] = 0.5 * ty;
  tau[cm::kActLeftFootRoll] = tau[cm::kActRightFootRoll] = 0.5 * tx;
  return tau;
}

}  // namespace stride::sim
