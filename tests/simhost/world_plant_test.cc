// The world side of the plant: body errors and payload, rigid feet, shaped ground,
// the bouncy contact law, joint friction and hard stops (plant_world.h, world.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "stride/core/model/robot_indices.h"
#include "stride/simhost/plant.h"
#include "stride/simhost/plant_world.h"
#include "stride/simhost/world.h"
#include "stride/tables/constants.h"

namespace stride::simhost {
namespace {

namespace cm = stride::core::model;
constexpr double kPeriod = stride::tables::kControlPeriod_s;
constexpr double kG = stride::tables::kGravity_mps2;

// Joint PD about the standing pose plus a CoP-like sagittal foot torque (world_test.cc).
std::array<double, 12> stand_pd(const GroundTruth& g, const std::array<double, 15>& q_ref) {
  std::array<double, 12> tau{};
  for (int a = 0; a < 8; ++a) {
    const int u = cm::u_of_actuator(a);
    const bool yaw = (a == cm::kActLeftHipZ || a == cm::kActRightHipZ);
    const double kp = yaw ? 30.0 : 800.0, kd = yaw ? 1.0 : 40.0;
    tau[a] = kp * (q_ref[u + 1] - g.q[u + 1]) - kd * g.u[u];
  }
  const double mg = stride::tables::kMass_kg * kG;
  const double x_feet = 0.5 * (g.foot[0].p_W_m[0] + g.foot[1].p_W_m[0]);
  const double ty = -(2.0 * mg * (g.p_W_com_m[0] - x_feet) + 0.4 * mg * g.v_W_com_mps[0]);
  tau[cm::kActLeftFootPitch] = tau[cm::kActRightFootPitch] = 0.5 * ty;
  return tau;
}

WorldConfig rigid_config() {
  Plant p;
  p.feet.model = "rigid";
  WorldConfig c;
  apply_plant_to_world(p, 1, &c);
  return c;
}

void stand(World& w, int periods, double knee_rad = 0.3) {
  const auto q_ref = World::standing_q(knee_rad);
  for (int k = 0; k < periods; ++k) {
    w.set_actuator_torques(stand_pd(w.truth(), q_ref));
    w.advance(kPeriod);
  }
}

double total_fz(const GroundTruth& g) { return g.foot[0].f_W_N[2] + g.foot[1].f_W_N[2]; }

// ---- body ----

TEST(WorldPlant, PayloadChangesTotalMassAndCom) {
  WorldConfig c;
  c.body.payload_kg = 3.0;
  c.body.payload_p_T_m = {0.05, 0.0, 0.0};
  World nominal, loaded(c);
  const GroundTruth a = nominal.truth(), b = loaded.truth();
  // Same q: the CoM moves toward the payload, 5 cm ahead of the torso CoM.
  const double m = stride::tables::kMass_kg + 3.0;
  const double dx = 3.0 * (a.q[cm::kQTorsoPos + 0] + 0.05 - a.p_W_com_m[0]) / m;
  EXPECT_NEAR(b.p_W_com_m[0] - a.p_W_com_m[0], dx, 1e-12);
  const double z_payload = a.q[cm::kQTorsoPos + 2] + 0.38;
  EXPECT_NEAR(b.p_W_com_m[2], (stride::tables::kMass_kg * a.p_W_com_m[2] + 3.0 * z_payload) / m, 1e-12);
  // Standing, the ground carries the new total weight.
  stand(loaded, 400);
  EXPECT_NEAR(total_fz(loaded.truth()), m * kG, 3.0);
}

TEST(WorldPlant, BodyErrorsAreSeededAndBounded) {
  Plant p;
  p.body.mass_error_max_frac = 0.05;
  p.body.com_error_max_m = 0.01;
  p.body.inertia_error_max_frac = 0.1;
  p.body.leg_length_error_max_m = 0.005;
  WorldConfig a, b, c;
  apply_plant_to_world(p, 7, &a);
  apply_plant_to_world(p, 7, &b);
  apply_plant_to_world(p, 8, &c);
  const BodyConfig nominal{};
  auto segs = [](const BodyConfig& x) {
    return std::array<SegmentConfig, 5>{x.torso, x.thigh[0], x.shank[0], x.thigh[1], x.shank[1]};
  };
  const auto sa = segs(a.body), sb = segs(b.body), sc = segs(c.body), sn = segs(nominal);
  int differ = 0;
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(std::memcmp(&sa[i], &sb[i], sizeof(SegmentConfig)), 0) << i;
    differ += std::memcmp(&sa[i], &sc[i], sizeof(SegmentConfig)) != 0;
    EXPECT_LE(std::fabs(sa[i].mass_kg / sn[i].mass_kg - 1.0), 0.05 + 1e-12);
    EXPECT_NE(sa[i].mass_kg, sn[i].mass_kg);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::fabs(sa[i].com_m[k] - sn[i].com_m[k]), 0.01 + 1e-12);
      EXPECT_LE(std::fabs(sa[i].inertia_kgm2[k] / sn[i].inertia_kgm2[k] - 1.0), 0.1 + 1e-12);
    }
  }
  EXPECT_EQ(differ, 5);
  for (int side = 0; side < 2; ++side) {
    EXPECT_LE(std::fabs(a.body.thigh_length_m[side] - 0.45), 0.005 + 1e-12);
    EXPECT_NE(a.body.shank_length_m[side], c.body.shank_length_m[side]);
  }
  // The simulated robot is built from them: the CoM differs by seed, not by run.
  World wa(a), wb(b), wc(c), wn;
  EXPECT_EQ(std::memcmp(wa.truth().p_W_com_m.data(), wb.truth().p_W_com_m.data(), 24), 0);
  EXPECT_GT(std::fabs(wa.truth().p_W_com_m[0] - wc.truth().p_W_com_m[0]), 1e-5);
  EXPECT_GT(std::fabs(wa.truth().p_W_com_m[0] - wn.truth().p_W_com_m[0]), 1e-5);
}

TEST(WorldPlant, SameSeedSameTrajectoryOtherSeedOther) {
  Plant p;
  p.feet.model = "rigid";
  p.body.mass_error_max_frac = 0.05;
  p.body.com_error_max_m = 0.01;
  p.actuators.coulomb_Nm = 2.0;
  p.actuators.viscous_Nms_per_rad = 1.0;
  p.ground.rough_amplitude_m = 0.005;
  auto run = [&](std::uint64_t seed) {
    WorldConfig c;
    apply_plant_to_world(p, seed, &c);
    World w(c);
    w.reset_standing(0.3);
    stand(w, 200);
    return w.truth();
  };
  const GroundTruth a = run(3), b = run(3), c = run(4);
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof(a.q)), 0);
  EXPECT_EQ(std::memcmp(a.u.data(), b.u.data(), sizeof(a.u)), 0);
  EXPECT_EQ(std::memcmp(a.ankle_q_rad.data(), b.ankle_q_rad.data(), sizeof(a.ankle_q_rad)), 0);
  EXPECT_NE(std::memcmp(a.q.data(), c.q.data(), sizeof(a.q)), 0);
}

// ---- rigid feet ----

TEST(WorldPlant, RigidFootStandsFlatWithCopInsideSole) {
  World w(rigid_config());
  stand(w, 800);  // 2 s
  const GroundTruth& g = w.truth();
  EXPECT_NEAR(total_fz(g), stride::tables::kMass_kg * kG, 5.0);
  EXPECT_LT(g.tilt_rad, 0.05);
  for (const FootTruth& f : g.foot) {
    EXPECT_EQ(f.corners_in_contact, 4);
    EXPECT_LT(std::fabs(f.cop_W_m[0] - f.p_W_m[0]), stride::tables::kFootHalfLength_m);
    EXPECT_LT(std::fabs(f.cop_W_m[1] - f.p_W_m[1]), stride::tables::kFootHalfWidth_m);
  }
}

// An ankle pitch torque below fz l/2 is carried with the foot flat (the CoP moves to
// x_ankle - tau / fz); above it, the CoP reaches the heel edge and the foot tips onto it.
TEST(WorldPlant, RigidFootTipsOnceCopPassesSoleEdge) {
  for (double frac : {0.6, 1.5}) {
    World w(rigid_config());
    stand(w, 400);
    const auto q_ref = World::standing_q(0.3);
    const double fz = w.truth().foot[0].f_W_N[2];
    ASSERT_GT(fz, 300.0);
    const double tau_y = frac * fz * stride::tables::kFootHalfLength_m;
    int min_corners = 4;
    double cop_dx = 0.0;
    for (int k = 0; k < 20; ++k) {  // 50 ms
      auto tau = stand_pd(w.truth(), q_ref);
      tau[cm::kActLeftFootPitch] = tau_y;
      w.set_actuator_torques(tau);
      w.advance(kPeriod);
      const FootTruth& f = w.truth().foot[0];
      min_corners = std::min(min_corners, f.corners_in_contact);
      cop_dx = f.cop_W_m[0] - f.p_W_m[0];
      if (frac < 1.0) {  // CoP in the sole at about -tau / fz
        EXPECT_EQ(f.corners_in_contact, 4) << k;
        EXPECT_NEAR(cop_dx, -tau_y / f.f_W_N[2], 0.02) << k;
      }
    }
    const FootTruth& f = w.truth().foot[0];
    const double tilt =
        std::acos(f.sole_z_W[0] * f.n_W[0] + f.sole_z_W[1] * f.n_W[1] + f.sole_z_W[2] * f.n_W[2]);
    if (frac > 1.0) {
      EXPECT_EQ(min_corners, 2);  // on the heel edge
      EXPECT_NEAR(cop_dx, -stride::tables::kFootHalfLength_m, 0.01);
      EXPECT_GT(tilt, 0.05);
      EXPECT_LT(f.sole_z_W[0], 0.0);  // toe up: the sole's normal leans back
    } else {
      EXPECT_LT(tilt, 0.03);  // flat but for the corners' compliance (23 N m / 1500 N m/rad)
    }
  }
}

// In free fall (no contact, gravity moves no joint) an ankle torque turns the ankle in
// its positive sense, and the reported angle is the joint's.
TEST(WorldPlant, AnkleDrivesActuateTheAnkleJoint) {
  World w(rigid_config());
  auto q = World::standing_q(0.3);
  q[cm::kQTorsoPos + 2] = 5.0;
  w.reset(q, {});
  std::array<double, 12> tau{};
  tau[cm::kActLeftFootRoll] = 0.5;
  tau[cm::kActRightFootPitch] = -0.5;
  w.set_actuator_torques(tau);
  w.advance(0.05);
  const GroundTruth& g = w.truth();
  EXPECT_FALSE(g.foot[0].in_contact);
  EXPECT_GT(g.ankle_u_radps[0][0], 0.5);
  EXPECT_LT(g.ankle_u_radps[1][1], -0.5);
  EXPECT_NEAR(g.ankle_u_radps[0][1], 0.0, 0.2);
  EXPECT_EQ(g.tau_applied[cm::kActLeftFootRoll], 0.5);
}

// A sideways push far above mu m g: the rigid soles slip, their friction held in the
// cone corner by corner (so the foot's total tangential force stays within mu fz).
TEST(WorldPlant, RigidFeetSlipInsideTheFrictionCone) {
  for (double f_push : {50.0, 2000.0}) {
    World w(rigid_config());
    stand(w, 200);
    const auto q_ref = World::standing_q(0.3);
    bool slipped = false;
    for (int k = 0; k < 80; ++k) {
      w.set_push_force({0.0, f_push, 0.0});
      w.set_actuator_torques(stand_pd(w.truth(), q_ref));
      w.advance(kPeriod);
      for (const FootTruth& f : w.truth().foot) {
        EXPECT_LE(std::hypot(f.f_W_N[0], f.f_W_N[1]), stride::tables::kFriction * f.f_W_N[2] + 1e-9);
        slipped |= f.slipping;
      }
    }
    EXPECT_EQ(slipped, f_push > 1000.0) << f_push;
  }
}

// A free foot driven against its ankle's mechanical range stops there.
TEST(WorldPlant, AnkleStopsHoldAFreeFoot) {
  World w(rigid_config());
  auto q = World::standing_q(0.3);
  q[cm::kQTorsoPos + 2] = 5.0;
  w.reset(q, {});
  std::array<double, 12> tau{};
  tau[cm::kActLeftFootPitch] = 5.0;
  tau[cm::kActLeftFootRoll] = -5.0;
  w.set_actuator_torques(tau);
  w.advance(0.4);
  const GroundTruth& g = w.truth();
  EXPECT_NEAR(g.ankle_q_rad[0][1], kAnklePitchStop_rad, 0.02);
  EXPECT_NEAR(g.ankle_q_rad[0][0], -kAnkleRollStop_rad, 0.02);
  EXPECT_NEAR(g.ankle_u_radps[0][1], 0.0, 0.1);
}

// ---- ground ----

TEST(WorldPlant, SlopeContactNormal) {
  for (const char* feet : {"point", "rigid"}) {
    Plant p;
    p.feet.model = feet;
    p.ground.slope_pitch_deg = 8.0;
    p.ground.slope_roll_deg = -4.0;
    WorldConfig c;
    apply_plant_to_world(p, 1, &c);
    World w(c);
    w.reset_standing(0.3);
    w.advance(0.01);
    const double tp = std::tan(8.0 * M_PI / 180), tr = std::tan(-4.0 * M_PI / 180);
    const double norm = std::sqrt(1 + tp * tp + tr * tr);
    EXPECT_NEAR(w.ground_height_m(1.0, 2.0), tp - 2.0 * tr, 1e-12);
    EXPECT_TRUE(w.truth().foot[0].in_contact || w.truth().foot[1].in_contact) << feet;
    for (const FootTruth& f : w.truth().foot) {
      EXPECT_NEAR(f.n_W[0], -tp / norm, 1e-9) << feet;
      EXPECT_NEAR(f.n_W[1], tr / norm, 1e-9) << feet;
      EXPECT_NEAR(f.n_W[2], 1 / norm, 1e-9) << feet;
    }
  }
}

TEST(WorldPlant, BoxUnderFootRaisesContact) {
  const World probe;
  const auto p_left = probe.standing_q(0.3);  // feet at x = 0, y = +/-0.10
  (void)p_left;
  WorldConfig c;
  c.ground.boxes.push_back({{0.0, 0.10}, {0.30, 0.15}, 0.03});  // under the left foot only
  World w(c);
  auto q = World::standing_q(0.3);
  q[cm::kQTorsoPos + 2] += 0.02;  // feet 2 cm above the floor, 1 cm into the box
  w.reset(q, {});
  const GroundTruth& g = w.truth();
  EXPECT_TRUE(g.foot[0].in_contact);
  EXPECT_FALSE(g.foot[1].in_contact);
  EXPECT_NEAR(g.foot[0].n_W[2], 1.0, 1e-12);
  EXPECT_GT(g.foot[0].f_W_N[2], 0.5 * c.contact.k_normal_Npm * 0.01);
  EXPECT_NEAR(w.ground_height_m(0.0, 0.10), 0.03, 1e-12);
  EXPECT_NEAR(w.ground_height_m(0.0, -0.10), 0.0, 1e-12);
}

// A point that enters a box from its side leaves by the nearest face: the side.
TEST(WorldPlant, BoxSideFacePushesSideways) {
  WorldConfig c;
  const auto q = World::standing_q(0.3);
  World w0;
  const double xf = w0.truth().foot[0].p_W_m[0];
  c.ground.boxes.push_back({{xf + 0.25 - 0.005, 0.0}, {0.5, 1.0}, 0.10});  // -x face 5 mm behind the feet
  World w(c);
  w.reset(q, {});
  for (const FootTruth& f : w.truth().foot) {
    ASSERT_TRUE(f.in_contact);
    EXPECT_NEAR(f.n_W[0], -1.0, 1e-12);
    EXPECT_LT(f.f_W_N[0], -100.0);
    EXPECT_NEAR(f.f_W_N[2], 0.0, 1e-9);
  }
}

TEST(WorldPlant, RoughGroundBoundedSeededAndInItsPatch) {
  Plant p;
  p.ground.rough_amplitude_m = 0.01;
  p.ground.rough_cell_m = 0.1;
  p.ground.rough_x_min_m = 0.5;
  p.ground.rough_x_max_m = 3.0;
  WorldConfig a, b, c;
  apply_plant_to_world(p, 11, &a);
  apply_plant_to_world(p, 11, &b);
  apply_plant_to_world(p, 12, &c);
  const World wa(a), wb(b), wc(c);
  double h_max = 0.0, h_sq = 0.0;
  int n = 0, differ = 0;
  for (double x = 0.6; x < 2.9; x += 0.013)
    for (double y = -1.0; y < 1.0; y += 0.017) {
      const double h = wa.ground_height_m(x, y);
      EXPECT_LE(std::fabs(h), 0.01);
      EXPECT_EQ(h, wb.ground_height_m(x, y));
      differ += h != wc.ground_height_m(x, y);
      h_max = std::max(h_max, std::fabs(h));
      h_sq += h * h;
      ++n;
    }
  EXPECT_GT(h_max, 0.008);                // uses its amplitude
  EXPECT_GT(std::sqrt(h_sq / n), 0.002);  // not mostly flat
  EXPECT_GT(differ, n * 9 / 10);
  EXPECT_EQ(wa.ground_height_m(0.3, 0.2), 0.0);  // before the patch
  EXPECT_EQ(wa.ground_height_m(3.2, 0.2), 0.0);  // after it
}

// ---- contact laws ----

// Drop the straight-legged robot 3 cm: the bouncy law rebounds with about the
// configured restitution (torso vertical speed out / in); the damped law does not bounce.
double drop_restitution(ContactLaw law, double e, bool* left_ground, FootModel feet = FootModel::kPoint) {
  WorldConfig c;
  c.contact.law = law;
  c.contact.restitution = e;
  if (law == ContactLaw::kBouncy) c.contact.k_normal_Npm = 1.0e6;
  c.feet.model = feet;
  World w(c);
  auto q = World::standing_q(0.0);
  q[cm::kQTorsoPos + 2] += 0.03;
  w.reset(q, {});
  double v_in = 0.0, v_out = 0.0;
  bool touched = false;
  *left_ground = false;
  const double h = w.step_s();
  for (int k = 0; k < 800 && !*left_ground; ++k) {
    const GroundTruth& g = w.truth();
    std::array<double, 12> tau{};
    for (int a = 0; a < 8; ++a) {
      const int u = cm::u_of_actuator(a);
      tau[a] = 3000.0 * (q[u + 1] - g.q[u + 1]) - 60.0 * g.u[u];
    }
    w.set_actuator_torques(tau);
    const bool before = g.foot[0].in_contact || g.foot[1].in_contact;
    const double vz = g.u[cm::kUTorsoLinVel + 2];
    w.step(1);
    const GroundTruth& n = w.truth();
    const bool now = n.foot[0].in_contact || n.foot[1].in_contact;
    if (!touched && now) {
      touched = true;
      v_in = vz;
    }
    if (touched && before && !now) {
      *left_ground = true;
      v_out = n.u[cm::kUTorsoLinVel + 2];
    }
    (void)h;
  }
  return touched && v_in < 0 ? -v_out / v_in : 0.0;
}

TEST(WorldPlant, BouncyLawBouncesWithItsRestitution) {
  for (double e : {0.5, 0.8}) {
    bool left = false;
    const double e_meas = drop_restitution(ContactLaw::kBouncy, e, &left);
    EXPECT_TRUE(left) << e;
    EXPECT_NEAR(e_meas, e, 0.1) << e;
  }
  bool left = true;
  drop_restitution(ContactLaw::kDamped, 0.0, &left);
  EXPECT_FALSE(left);
}

TEST(WorldPlant, BouncyRigidFootLeavesTheGroundAgain) {
  bool left = false;
  const double e_meas = drop_restitution(ContactLaw::kBouncy, 0.8, &left, FootModel::kRigid);
  EXPECT_TRUE(left);
  EXPECT_GT(e_meas, 0.5);
}

// ---- joints ----

// In free fall the knee sees only its drive and its passive torques.
GroundTruth free_fall(const JointPassiveConfig& j, double knee_tau_Nm, double t_s) {
  WorldConfig c;
  c.joints = j;
  World w(c);
  auto q = World::standing_q(0.3);
  q[cm::kQTorsoPos + 2] = 5.0;
  w.reset(q, {});
  std::array<double, 12> tau{};
  tau[cm::kActLeftKnee] = knee_tau_Nm;
  w.set_actuator_torques(tau);
  w.advance(t_s);
  return w.truth();
}

TEST(WorldPlant, CoulombFrictionHoldsASmallTorqueViscousLimitsSpeed) {
  const int u = cm::kULeftKnee;
  JointPassiveConfig none, coulomb, viscous;
  coulomb.coulomb_Nm = 2.0;
  viscous.viscous_Nms_per_rad = 5.0;
  const GroundTruth a = free_fall(none, 1.0, 0.3), b = free_fall(coulomb, 1.0, 0.3),
                    c = free_fall(viscous, 1.0, 0.5);
  EXPECT_GT(a.u[u], 0.5);              // free: accelerates
  EXPECT_LT(std::fabs(b.u[u]), 0.05);  // held by 2 N m (smoothed: creeps at < 0.05 rad/s)
  EXPECT_NEAR(b.tau_passive_Nm[cm::kActLeftKnee], -1.0, 0.05);
  EXPECT_NEAR(c.u[u], 1.0 / 5.0, 0.03);  // terminal speed tau / b
}

TEST(WorldPlant, HardStopStopsAJointDrivenIntoIt) {
  const int q_knee = cm::q_knee(cm::Side::kLeft);
  JointPassiveConfig stops;
  stops.hard_stops = true;
  const GroundTruth a = free_fall({}, -30.0, 0.4), b = free_fall(stops, -30.0, 0.4);
  EXPECT_LT(a.q[q_knee], -0.5);  // no stop: far past straight
  EXPECT_NEAR(b.q[q_knee], kJointStopMin_rad[cm::kActLeftKnee], 0.01);
  EXPECT_NEAR(b.u[cm::kULeftKnee], 0.0, 0.05);
  EXPECT_NEAR(b.tau_passive_Nm[cm::kActLeftKnee], 30.0, 3.0);
}

}  // namespace
}  // namespace stride::simhost
