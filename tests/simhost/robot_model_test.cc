// The bare Simbody robot: sizes, mass, standing CoM, coordinate convention.
#include "stride/simhost/robot_model.h"

#include <gtest/gtest.h>

#include "stride/core/model/robot_params.h"

namespace stride::simhost {
namespace {

using namespace SimTK;

TEST(RobotModel, SizesAndOrder) {
  RobotModel m;
  State s = m.default_state();
  EXPECT_EQ(s.getNQ(), kNq);
  EXPECT_EQ(s.getNU(), kNu);
  EXPECT_EQ(int(m.torso.getMobilizedBodyIndex()), 1);
  EXPECT_EQ(int(m.thigh[0].getMobilizedBodyIndex()), 2);
  EXPECT_EQ(int(m.shank[0].getMobilizedBodyIndex()), 3);
  EXPECT_EQ(int(m.thigh[1].getMobilizedBodyIndex()), 4);
  EXPECT_EQ(int(m.shank[1].getMobilizedBodyIndex()), 5);
  EXPECT_EQ(m.thigh[0].getFirstUIndex(s), kUHip[0]);
  EXPECT_EQ(m.shank[0].getFirstUIndex(s), kUKnee[0]);
  EXPECT_EQ(m.thigh[1].getFirstUIndex(s), kUHip[1]);
  EXPECT_EQ(m.shank[1].getFirstUIndex(s), kUKnee[1]);
  EXPECT_EQ(m.thigh[0].getFirstQIndex(s), kQHip[0]);
  EXPECT_EQ(m.shank[1].getFirstQIndex(s), kQKnee[1]);
}

TEST(RobotModel, MassAndStandingCom) {
  RobotModel m;
  State s = m.default_state();
  EXPECT_NEAR(m.matter.calcSystemMass(s), stride::core::model::kTotalMass_kg, 1e-12);
  const Vec3 com = m.com_position(s);
  EXPECT_NEAR(com[0], 0.0, 1e-12);
  EXPECT_NEAR(com[1], 0.0, 1e-12);
  EXPECT_NEAR(com[2], 1.00, 0.02);  // DESIGN.md section 6: standing CoM 1.00 +/- 0.02 m
  for (int side = 0; side < 2; ++side) {
    const Vec3 p = m.foot_position(s, side);
    EXPECT_NEAR(p[2], 0.0, 1e-12);
    EXPECT_NEAR(p[1], side == 0 ? 0.1 : -0.1, 1e-12);
  }
}

TEST(RobotModel, KneeFlexionMovesFootBackward) {
  RobotModel m;
  State s = m.default_state();
  m.shank[0].setOneQ(s, 0, 0.3);
  m.system.realize(s, Stage::Position);
  const Vec3 p = m.foot_position(s, 0);
  EXPECT_NEAR(p[0], -0.45 * std::sin(0.3), 1e-12);
  EXPECT_NEAR(p[2], 0.45 - 0.45 * std::cos(0.3), 1e-12);
}

TEST(RobotModel, HipGimbalIsBodyFixedXYZ) {
  RobotModel m;
  State s = m.default_state();
  const Vec3 qhip(0.2, -0.3, 0.4);
  m.thigh[1].setQ(s, qhip);
  m.system.realize(s, Stage::Position);
  const Rotation expected(BodyRotationSequence, qhip[0], XAxis, qhip[1], YAxis, qhip[2], ZAxis);
  const Rotation R = m.thigh[1].getBodyRotation(s);
  EXPECT_LT((R.asMat33() - expected.asMat33()).norm(), 1e-12);
  // Each hip generalised force equals the torque about its serial revolute axis:
  // the u of a Gimbal is qdot (Simbody MobilizedBody_Gimbal.h).
  m.thigh[1].setU(s, Vec3(0, 0, 1.0));
  m.system.realize(s, Stage::Velocity);
  const Vec3 w = m.thigh[1].getBodyAngularVelocity(s);
  EXPECT_LT((w - R * Vec3(0, 0, 1)).norm(), 1e-12);  // yaw rate about the thigh's own z
}

}  // namespace
}  // namespace stride::simhost
