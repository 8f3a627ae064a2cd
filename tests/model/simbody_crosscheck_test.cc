// Cross-check of the core's fixed-size dynamics against Simbody, on the
// simulator's own model (simhost's RobotModel), so the two cannot drift apart.
// 2000 seeded random states; agreement to 1e-9 relative error.
#include <gtest/gtest.h>

#include <random>

#include "stride/core/model/dynamics.h"
#include "stride/simhost/robot_model.h"

namespace {

using namespace stride::core::model;
using SimTK::MobilizedBodyIndex;

constexpr int kStates = 2000;
constexpr double kRelTol = 1e-9;

// max |a - b| / max(max |b|, 1): relative to the reference's scale.
template <class A, class B>
double rel_err(const A& a, const B& b) {
  double diff = 0.0, scale = 1.0;
  for (int i = 0; i < a.rows(); ++i) {
    for (int j = 0; j < a.cols(); ++j) {
      diff = std::max(diff, std::abs(a(i, j) - b(i, j)));
      scale = std::max(scale, std::abs(b(i, j)));
    }
  }
  return diff / scale;
}

struct RandomState {
  VecQ q;
  VecU u;
  VecU udot;
};

RandomState make_state(std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  RandomState s;
  Eigen::Vector4d quat(n01(rng), n01(rng), n01(rng), n01(rng));
  quat.normalize();
  s.q.head<4>() = quat;
  s.q.segment<3>(kQTorsoPos) = Vec3(uni(rng), uni(rng), 1.0 + 0.5 * uni(rng));
  for (int side = 0; side < 2; ++side) {
    const Side sd = static_cast<Side>(side);
    for (int k = 0; k < 3; ++k) s.q[q_hip(sd) + k] = 1.2 * uni(rng);
    s.q[q_knee(sd)] = 1.0 + 1.2 * uni(rng);
  }
  for (int i = 0; i < kNu; ++i) {
    s.u[i] = 2.0 * n01(rng);
    s.udot[i] = 5.0 * n01(rng);
  }
  return s;
}

class SimbodyCrossCheck : public ::testing::Test {
 protected:
  stride::simhost::RobotModel sim;
  Model model;
  SimTK::State state = sim.default_state();

  void set(const RandomState& rs) {
    for (int i = 0; i < kNq; ++i) state.updQ()[i] = rs.q[i];
    for (int i = 0; i < kNu; ++i) state.updU()[i] = rs.u[i];
    sim.system.realize(state, SimTK::Stage::Dynamics);
  }
};

TEST_F(SimbodyCrossCheck, LayoutMatches) {
  EXPECT_EQ(state.getNQ(), kNq);
  EXPECT_EQ(state.getNU(), kNu);
  EXPECT_EQ(sim.torso.getMobilizedBodyIndex(), MobilizedBodyIndex(simbody_index(kBodyTorso)));
  EXPECT_EQ(sim.thigh[0].getMobilizedBodyIndex(), MobilizedBodyIndex(simbody_index(kBodyLeftThigh)));
  EXPECT_EQ(sim.shank[0].getMobilizedBodyIndex(), MobilizedBodyIndex(simbody_index(kBodyLeftShank)));
  EXPECT_EQ(sim.thigh[1].getMobilizedBodyIndex(), MobilizedBodyIndex(simbody_index(kBodyRightThigh)));
  EXPECT_EQ(sim.shank[1].getMobilizedBodyIndex(), MobilizedBodyIndex(simbody_index(kBodyRightShank)));
  EXPECT_EQ(sim.thigh[0].getFirstUIndex(state), SimTK::UIndex(kULeftHip));
  EXPECT_EQ(sim.shank[1].getFirstUIndex(state), SimTK::UIndex(kURightKnee));
  EXPECT_EQ(sim.shank[0].getFirstQIndex(state), SimTK::QIndex(kQLeftKnee));
  EXPECT_EQ(sim.thigh[1].getFirstQIndex(state), SimTK::QIndex(kQRightHip));
}

TEST_F(SimbodyCrossCheck, RandomStatesAgreeTo1e9) {
  std::mt19937_64 rng(20240505);
  Data d;
  double worst_M = 0, worst_res = 0, worst_J = 0, worst_Jdu = 0, worst_com = 0, worst_vcom = 0, worst_L = 0,
         worst_pf = 0;
  for (int n = 0; n < kStates; ++n) {
    const RandomState rs = make_state(rng);
    set(rs);
    forward_kinematics(model, rs.q, rs.u, d);
    mass_matrix(model, d);
    bias_forces(model, d);

    // Mass matrix.
    SimTK::Matrix Ms;
    sim.matter.calcM(state, Ms);
    MatUU Mref;
    for (int i = 0; i < kNu; ++i)
      for (int j = 0; j < kNu; ++j) Mref(i, j) = Ms(i, j);
    worst_M = std::max(worst_M, rel_err(d.M, Mref));

    // Residual M udot + h (gravity as the applied body forces).
    const SimTK::Vector_<SimTK::SpatialVec>& fb =
        sim.system.getRigidBodyForces(state, SimTK::Stage::Dynamics);
    const SimTK::Vector& fm = sim.system.getMobilityForces(state, SimTK::Stage::Dynamics);
    SimTK::Vector udot_s(kNu), res_s;
    for (int i = 0; i < kNu; ++i) udot_s[i] = rs.udot[i];
    sim.matter.calcResidualForceIgnoringConstraints(state, fm, fb, udot_s, res_s);
    VecU res_ref;
    for (int i = 0; i < kNu; ++i) res_ref[i] = res_s[i];
    const VecU res_core = d.M * rs.udot + d.h;
    worst_res = std::max(worst_res, rel_err(res_core, res_ref));
    worst_res = std::max(worst_res, rel_err(inverse_dynamics(model, d, rs.udot), res_ref));

    // Feet: station Jacobian, bias, position.
    for (int side = 0; side < 2; ++side) {
      SimTK::Matrix Js;
      sim.matter.calcStationJacobian(state, sim.shank[side].getMobilizedBodyIndex(),
                                     stride::simhost::foot_station_in_shank(), Js);
      Jac3 Jref;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < kNu; ++j) Jref(i, j) = Js(i, j);
      worst_J = std::max(worst_J, rel_err(d.J_foot[side], Jref));
      const SimTK::Vec3 b = sim.matter.calcBiasForStationJacobian(
          state, sim.shank[side].getMobilizedBodyIndex(), stride::simhost::foot_station_in_shank());
      worst_Jdu = std::max(worst_Jdu, rel_err(d.Jdotu_foot_mps2[side], Vec3(b[0], b[1], b[2])));
      const SimTK::Vec3 pf = sim.foot_position(state, side);
      worst_pf = std::max(worst_pf, rel_err(d.p_W_foot_m[side], Vec3(pf[0], pf[1], pf[2])));
      const SimTK::Vec3 vf = sim.foot_velocity(state, side);
      worst_pf = std::max(worst_pf, rel_err(d.v_W_foot_mps[side], Vec3(vf[0], vf[1], vf[2])));
    }

    // System CoM, its velocity, central angular momentum.
    const SimTK::Vec3 c = sim.com_position(state);
    worst_com = std::max(worst_com, rel_err(d.com_W_m, Vec3(c[0], c[1], c[2])));
    const SimTK::Vec3 vc = sim.com_velocity(state);
    worst_vcom = std::max(worst_vcom, rel_err(d.comdot_W_mps, Vec3(vc[0], vc[1], vc[2])));
    const SimTK::SpatialVec Lc = sim.matter.calcSystemCentralMomentum(state);
    worst_L = std::max(worst_L, rel_err(d.L_com_W, Vec3(Lc[0][0], Lc[0][1], Lc[0][2])));
  }
  EXPECT_LE(worst_M, kRelTol);
  EXPECT_LE(worst_res, kRelTol);
  EXPECT_LE(worst_J, kRelTol);
  EXPECT_LE(worst_Jdu, kRelTol);
  EXPECT_LE(worst_pf, kRelTol);
  EXPECT_LE(worst_com, kRelTol);
  EXPECT_LE(worst_vcom, kRelTol);
  EXPECT_LE(worst_L, kRelTol);
  RecordProperty("worst_M", std::to_string(worst_M));
  std::printf(
      "worst relative errors over %d states: M %.2e  M*udot+h %.2e  J_foot %.2e  Jdot*u %.2e  "
      "foot p/v %.2e  com %.2e  comdot %.2e  L_com %.2e\n",
      kStates, worst_M, worst_res, worst_J, worst_Jdu, worst_pf, worst_com, worst_vcom, worst_L);
}

}  // namespace
