#pragma once
// A fixed, feedback-driven run of the world (joint PD about the standing pose, foot
// torques, a push forward then sideways hard enough to slip), recorded per control
// period: the golden trajectory of world_golden_test.cc.
#include <array>
#include <cstring>
#include <vector>

#include "stride/core/model/robot_indices.h"
#include "stride/simhost/world.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

inline std::vector<double> golden_run(World& w) {
  namespace cm = stride::core::model;
  const auto q_ref = World::standing_q(0.3);
  std::vector<double> rec;
  for (int k = 0; k < 600; ++k) {  // 1.5 s
    const GroundTruth& g = w.truth();
    std::array<double, 12> tau{};
    for (int a = 0; a < 8; ++a) {
      const int u = cm::u_of_actuator(a);
      const bool yaw = (a == cm::kActLeftHipZ || a == cm::kActRightHipZ);
      const double kp = yaw ? 30.0 : 800.0, kd = yaw ? 1.0 : 40.0;
      tau[a] = kp * (q_ref[u + 1] - g.q[u + 1]) - kd * g.u[u] + 5.0 * std::sin(0.05 * k + a);
    }
    const double mg = stride::tables::kMass_kg * stride::tables::kGravity_mps2;
    const double x_feet = 0.5 * (g.foot[0].p_W_m[0] + g.foot[1].p_W_m[0]);
    const double ty = -(2.0 * mg * (g.p_W_com_m[0] - x_feet) + 0.4 * mg * g.v_W_com_mps[0]);
    tau[cm::kActLeftFootPitch] = tau[cm::kActRightFootPitch] = 0.5 * ty;
    tau[cm::kActLeftFootRoll] = 20.0 * std::sin(0.03 * k);
    tau[cm::kActRightFootRoll] = -20.0 * std::sin(0.03 * k);
    w.set_actuator_torques(tau);
    w.set_push_force({k > 100 && k < 140 ? 120.0 : 0.0, k > 300 && k < 320 ? 1500.0 : 0.0, 0.0});
    w.advance(stride::tables::kControlPeriod_s);
    const GroundTruth& h = w.truth();
    rec.insert(rec.end(), h.q.begin(), h.q.end());
    rec.insert(rec.end(), h.u.begin(), h.u.end());
    rec.insert(rec.end(), h.p_W_com_m.begin(), h.p_W_com_m.end());
    rec.insert(rec.end(), h.f_T_imu_mps2.begin(), h.f_T_imu_mps2.end());
    for (const FootTruth& f : h.foot) {
      rec.insert(rec.end(), f.f_W_N.begin(), f.f_W_N.end());
      rec.insert(rec.end(), f.tau_W_Nm.begin(), f.tau_W_Nm.end());
      rec.push_back(f.slipping ? 1.0 : 0.0);
    }
  }
  return rec;
}

}  // namespace stride::simhost
