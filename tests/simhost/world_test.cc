// The simulated world: contact, clamps, pushes, determinism.
#include "stride/simhost/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "stride/core/model/robot_indices.h"
#include "stride/tables/constants.h"

namespace stride::simhost {
namespace {

namespace cm = stride::core::model;

// A joint-space PD about the standing pose plus gravity-ish feedforward, computed
// from ground truth (no CAN): enough to stand.
std::array<double, 12> stand_pd(const GroundTruth& g, const std::array<double, 15>& q_ref) {
  std::array<double, 12> tau{};
  for (int a = 0; a < 8; ++a) {
    const int u = cm::u_of_actuator(a);
    const int q = u + 1;  // joint q index = u index + 1 (quaternion has 4 q, 3 u)
    const bool yaw = (a == cm::kActLeftHipZ || a == cm::kActRightHipZ);  // tiny inertia
    const double kp = yaw ? 30.0 : 800.0, kd = yaw ? 1.0 : 40.0;
    tau[a] = kp * (q_ref[q] - g.q[q]) - kd * g.u[u];
  }
  // No ankles: sagittal balance needs the foot pitch torques (a positive tau_y
  // accelerates the CoM forward), like a CoP shift under the feet.
  const double mg = stride::tables::kMass_kg * stride::tables::kGravity_mps2;
  const double x_feet = 0.5 * (g.foot[0].p_W_m[0] + g.foot[1].p_W_m[0]);
  const double ty = -(2.0 * mg * (g.p_W_com_m[0] - x_feet) + 0.4 * mg * g.v_W_com_mps[0]);
  tau[cm::kActLeftFootPitch] = tau[cm::kActRightFootPitch] = 0.5 * ty;
  return tau;
}

TEST(World, StandsOnGroundWithStaticDeflection) {
  World w;
  const auto q_ref = World::standing_q(0.3);
  for (int k = 0; k < 400; ++k) {  // 1 s at 400 Hz
    w.set_actuator_torques(stand_pd(w.truth(), q_ref));
    w.advance(stride::tables::kControlPeriod_s);
  }
  const GroundTruth& g = w.truth();
  EXPECT_NEAR(g.t_s, 1.0, 1e-9);
  EXPECT_EQ(g.steps, 2000);
  double fz = 0;
  for (const auto& f : g.foot) {
    EXPECT_TRUE(f.in_contact);
    fz += f.f_W_N[2];
  }
  EXPECT_NEAR(fz, stride::tables::kMass_kg * stride::tables::kGravity_mps2, 5.0);
  EXPECT_LT(g.tilt_rad, 0.05);
  EXPECT_GT(g.p_W_torso_com_m[2], 1.1);
  // Accelerometer at rest reads +g along torso z.
  EXPECT_NEAR(g.f_T_imu_mps2[2], stride::tables::kGravity_mps2, 0.3);
}

TEST(World, FallsWithoutTorques) {
  World w;
  int k = 0;
  for (; k < 800 && w.truth().p_W_torso_com_m[2] >= 0.6; ++k) w.advance(stride::tables::kControlPeriod_s);
  EXPECT_LT(w.truth().p_W_torso_com_m[2], 0.6);
  EXPECT_GT(k, 40);  // not instantly: it has to fold first
}

TEST(World, FootTorquesClampedAndOnlyInContact) {
  World w;
  std::array<double, 12> tau{};
  tau[cm::kActLeftFootRoll] = 1000.0;
  tau[cm::kActLeftFootPitch] = -1000.0;
  w.set_actuator_torques(tau);
  const GroundTruth& g = w.truth();
  const double fz = g.foot[0].f_W_N[2];
  ASSERT_GT(fz, 100.0);
  EXPECT_NEAR(g.tau_applied[cm::kActLeftFootRoll], stride::tables::kFootHalfWidth_m * fz, 1e-9);
  EXPECT_NEAR(g.tau_applied[cm::kActLeftFootPitch], -stride::tables::kFootHalfLength_m * fz, 1e-9);
  // Lift the robot: no contact, no foot torque.
  auto q = World::standing_q(0.3);
  q[cm::kQTorsoPos + 2] += 0.1;
  w.reset(q, {});
  w.set_actuator_torques(tau);
  EXPECT_FALSE(w.truth().foot[0].in_contact);
  EXPECT_EQ(w.truth().tau_applied[cm::kActLeftFootRoll], 0.0);
}

TEST(World, FrictionConeHoldsAndSlipResetsRestPoint) {
  // A sideways push well below mu m g: feet stick; far above: they slip.
  for (double f_push : {50.0, 2000.0}) {
    World w;
    const auto q_ref = World::standing_q(0.3);
    bool slipped = false;
    for (int k = 0; k < 80; ++k) {
      w.set_push_force({0.0, f_push, 0.0});
      w.set_actuator_torques(stand_pd(w.truth(), q_ref));
      w.advance(stride::tables::kControlPeriod_s);
      for (const auto& f : w.truth().foot) {
        const double ft = std::hypot(f.f_W_N[0], f.f_W_N[1]);
        EXPECT_LE(ft, stride::tables::kFriction * f.f_W_N[2] + 1e-9);
        slipped |= f.slipping;
      }
    }
    EXPECT_EQ(slipped, f_push > 1000.0) << f_push;
  }
}

TEST(World, BitwiseDeterministic) {
  auto run = []() {
    World w;
    const auto q_ref = World::standing_q(0.3);
    for (int k = 0; k < 200; ++k) {
      w.set_push_force({k > 40 && k < 80 ? 150.0 : 0.0, 0.0, 0.0});
      w.set_actuator_torques(stand_pd(w.truth(), q_ref));
      w.advance(stride::tables::kControlPeriod_s);
    }
    return w.truth();
  };
  const GroundTruth a = run();
  const GroundTruth b = run();
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof(a.q)), 0);
  EXPECT_EQ(std::memcmp(a.u.data(), b.u.data(), sizeof(a.u)), 0);
}

TEST(World, PushMovesComInItsDirection) {
  World w;
  const auto q_ref = World::standing_q(0.3);
  const double y0 = w.truth().p_W_com_m[1];
  for (int k = 0; k < 40; ++k) {  // 0.1 s of 200 N to the left: 20 N s
    w.set_push_force({0.0, 200.0, 0.0});
    w.set_actuator_torques(stand_pd(w.truth(), q_ref));
    w.advance(stride::tables::kControlPeriod_s);
  }
  EXPECT_GT(w.truth().v_W_com_mps[1], 0.05);
  EXPECT_GT(w.truth().p_W_com_m[1], y0);
}

}  // namespace
}  // namespace stride::simhost
