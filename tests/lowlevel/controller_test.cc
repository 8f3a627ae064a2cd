// The low-level controller's torques produce the desired accelerations in the
// model's own constrained forward dynamics (point contacts at the stance
// feet), on seeded random states, within stated residual bounds; zero heap.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "alloc_guard.h"
#include "stride/core/lowlevel/controller.h"

namespace {

using namespace stride::core;
using namespace stride::core::model;
using namespace stride::core::lowlevel;
using stride::core::estimation::Estimate;

// Residual bounds asserted below (measured worst cases are printed).
constexpr double kComAccelTol_mps2 = 2e-4;    ///< CoM acceleration vs. desired
constexpr double kSwingAccelTol_mps2 = 1e-3;  ///< swing foot acceleration vs. desired
constexpr double kForceTol_N = 0.05;          ///< contact force vs. planned wrench

// A random near-standing state: knees bent, small random joint and torso
// perturbations and speeds; the stance feet have zero velocity.
struct Sample {
  VecQ q;
  VecU u;
};

Sample random_state(std::mt19937_64& rng, const Model& model, std::array<bool, 2> contact) {
  std::normal_distribution<double> n01(0, 1);
  Sample s;
  s.q.setZero();
  const Eigen::Quaterniond qt(Eigen::AngleAxisd(0.1 * n01(rng), Vec3::UnitZ()) *
                              Eigen::AngleAxisd(0.01 * n01(rng), Vec3::UnitY()) *
                              Eigen::AngleAxisd(0.01 * n01(rng), Vec3::UnitX()));
  s.q[0] = qt.w();
  s.q[1] = qt.x();
  s.q[2] = qt.y();
  s.q[3] = qt.z();
  s.q[kQTorsoPos + 2] = 0.85;
  for (int l = 0; l < 2; ++l) {
    const Side sd = static_cast<Side>(l);
    s.q[q_hip(sd)] = 0.05 * n01(rng);
    s.q[q_hip(sd) + 1] = -0.3 + 0.1 * n01(rng);
    s.q[q_hip(sd) + 2] = 0.05 * n01(rng);
    s.q[q_knee(sd)] = 0.6 + 0.1 * n01(rng);
  }
  if (!contact[1]) {  // right leg swinging: lift it
    s.q[kQRightHip + 1] = -0.6;
    s.q[kQRightKnee] = 1.0;
  }
  s.u.setZero();
  for (int i = 0; i < 3; ++i) s.u[i] = 0.05 * n01(rng);
  for (int i = kUFirstJoint; i < kNu; ++i) s.u[i] = 0.3 * n01(rng);
  // Torso linear velocity such that the first contact foot stands still.
  Data d;
  forward_kinematics(model, s.q, s.u, d);
  const int st = contact[0] ? 0 : 1;
  s.u.segment<3>(kUTorsoLinVel) -= d.v_W_foot_mps[st];
  if (contact[0] && contact[1]) {
    // Make the second foot still too: adjust its knee/hip rates by least squares.
    forward_kinematics(model, s.q, s.u, d);
    const Eigen::Matrix<double, 3, 4> Jr = d.J_foot[1].block<3, 4>(0, kURightHip);
    const Eigen::Vector4d du = Jr.transpose() * (Jr * Jr.transpose()).ldlt().solve(-d.v_W_foot_mps[1]);
    s.u.segment<4>(kURightHip) += du;
  }
  return s;
}

Estimate estimate_of(const Model& model, const Sample& s, std::array<bool, 2> contact, Data& d) {
  forward_kinematics(model, s.q, s.u, d);
  Estimate e;
  e.q = d.q;
  e.u = s.u;
  e.R_WT = d.R_WB[kBodyTorso];
  e.omega_W_torso_radps = s.u.head<3>();
  e.contact = contact;
  e.stance = contact[0] ? Side::kLeft : Side::kRight;
  e.transitions = 0;
  e.com_W_m = d.com_W_m;
  e.comdot_W_mps = d.comdot_W_mps;
  e.p_W_foot_m = d.p_W_foot_m;
  e.v_W_foot_mps = d.v_W_foot_mps;
  const auto st = static_cast<std::size_t>(side_index(e.stance));
  e.c_ics_m = d.com_W_m - d.p_W_foot_m[st];
  e.cdot_ics_mps = d.comdot_W_mps - d.v_W_foot_mps[st];
  return e;
}

// Forward dynamics with the contact feet held by point constraints.
struct Fd {
  VecU udot;
  std::array<Vec3, 2> f;
};
Fd forward_dynamics(const Data& d, const std::array<bool, 2>& contact, const LowLevelOutput& o) {
  // Per contact foot: the point (3 rows) and no spin about the vertical (1 row,
  // the ground's torsional friction, as in simhost), which the DBFC plans with.
  const int nc = 4 * ((contact[0] ? 1 : 0) + (contact[1] ? 1 : 0));
  const int n = kNu + nc;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  K.topLeftCorner(kNu, kNu) = d.M;
  // Applied: joint torques and foot torques (the actuators); -h.
  VecU Q = -d.h;
  for (int i = 0; i < kNumLegJoints; ++i) Q[kUFirstJoint + i] += o.tau_Nm[static_cast<std::size_t>(i)];
  for (int l = 0; l < 2; ++l) {
    if (!contact[static_cast<std::size_t>(l)]) continue;
    const Side s = static_cast<Side>(l);
    Q += d.Jw_shank[l].row(0).transpose() * o.tau_Nm[static_cast<std::size_t>(act_foot_roll(s))];
    Q += d.Jw_shank[l].row(1).transpose() * o.tau_Nm[static_cast<std::size_t>(act_foot_pitch(s))];
  }
  r.head(kNu) = Q;
  int row = kNu;
  for (int l = 0; l < 2; ++l) {
    if (!contact[static_cast<std::size_t>(l)]) continue;
    K.block(0, row, kNu, 3) = -d.J_foot[l].transpose();
    K.block(row, 0, 3, kNu) = d.J_foot[l];
    r.segment(row, 3) = -d.Jdotu_foot_mps2[l];
    K.block(0, row + 3, kNu, 1) = -d.Jw_shank[l].row(2).transpose();
    K.block(row + 3, 0, 1, kNu) = d.Jw_shank[l].row(2);
    r(row + 3) = -d.Jdotu_shank_radps2[l].z();
    row += 4;
  }
  const Eigen::VectorXd x = K.fullPivLu().solve(r);
  Fd out;
  out.udot = x.head(kNu);
  row = kNu;
  for (int l = 0; l < 2; ++l) {
    out.f[static_cast<std::size_t>(l)].setZero();
    if (!contact[static_cast<std::size_t>(l)]) continue;
    out.f[static_cast<std::size_t>(l)] = x.segment(row, 3);
    row += 4;
  }
  return out;
}

void run_cases(std::array<bool, 2> contact, std::uint64_t seed) {
  Model model;
  LowLevelController ctl(model);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  double worst_com = 0, worst_swing = 0, worst_f = 0;
  int checked = 0, n_inf = 0, n_sat = 0;
  for (int i = 0; i < 500; ++i) {
    const Sample s = random_state(rng, model, contact);
    Data d;
    const Estimate e = estimate_of(model, s, contact, d);
    LowLevelCommand cmd;
    // Demands the contacts can meet: in single support the LIPM acceleration
    // of the CoM about the stance foot plus a part the CoP can add.
    const double w2 = 9.81 / 0.95;
    const Vec3 rel = e.com_W_m - e.p_W_foot_m[contact[0] ? 0 : 1];
    const bool single = !(contact[0] && contact[1]);
    cmd.cddot_x_des_mps2 = (single ? w2 * rel.x() : 0.0) + 0.3 * n01(rng);
    cmd.cddot_y_des_mps2 = (single ? w2 * rel.y() : 0.0) + 0.15 * n01(rng);
    cmd.pddot_swing_des_W_mps2 = Vec3(2 * n01(rng), 1 * n01(rng), 2 * n01(rng));
    cmd.torso_yaw_des_rad = estimation::yaw_of(e.R_WT);
    // A foot is a swing foot only when the high level lifts it (an unlifted
    // foot that loses its load is held as a contact: HeldFootLatch below).
    cmd.lift = {!contact[0], !contact[1]};
    ctl.reset();
    LowLevelOutput o;
    const Status st = ctl.step(e, d, cmd, 0.0025, o);
    ASSERT_NE(st, Status::kNonFinite);
    n_inf += o.force_infeasible;
    n_sat += o.torque_saturated;
    if (o.force_infeasible || o.torque_saturated)
      continue;  // demands outside the limits: not a tracking case
    ++checked;
    const Fd fd = forward_dynamics(d, contact, o);
    // CoM acceleration: the commanded horizontal part and the height PD's vertical part.
    const Vec3 a_com = d.J_com * fd.udot + d.Jdotu_com_mps2;
    const Vec3 a_des = o.f_des_W_N / model.total_mass_kg + model.gravity_W_mps2;
    worst_com = std::max(worst_com, (a_com - a_des).norm());
    EXPECT_NEAR(a_des.x(), cmd.cddot_x_des_mps2, 1e-12);
    for (int l = 0; l < 2; ++l) {
      if (contact[static_cast<std::size_t>(l)]) {
        worst_f = std::max(
            worst_f,
            (fd.f[static_cast<std::size_t>(l)] - o.wrench[static_cast<std::size_t>(l)].f_W_N).norm());
      } else {
        const Vec3 a_sw = d.J_foot[l] * fd.udot + d.Jdotu_foot_mps2[l];
        worst_swing = std::max(worst_swing, (a_sw - cmd.pddot_swing_des_W_mps2).norm());
      }
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_LT(worst_com, kComAccelTol_mps2);
  EXPECT_LT(worst_swing, kSwingAccelTol_mps2);
  EXPECT_LT(worst_f, kForceTol_N);
  std::printf("(%d infeasible, %d saturated) ", n_inf, n_sat);
  std::printf(
      "contact L%d R%d: %d tracking cases, worst |a_com - des| %.2e m/s^2, |a_swing - des| %.2e m/s^2, "
      "|f - planned| %.2e N\n",
      contact[0], contact[1], checked, worst_com, worst_swing, worst_f);
}

TEST(LowLevel, DoubleSupportTorquesProduceDesiredAccelerations) { run_cases({true, true}, 40); }
TEST(LowLevel, LeftSupportTorquesProduceDesiredAccelerations) { run_cases({true, false}, 41); }

// The lift latch: a foot that loses its load without having been lifted is
// planned as a contact (held, little shear); once lifted it stays a swing foot
// after lift goes false until it is loaded again; then it is held again.
TEST(LowLevel, HeldFootLatch) {
  Model model;
  LowLevelController ctl(model);
  std::mt19937_64 rng(44);
  const Sample s = random_state(rng, model, {true, true});
  Data d;
  const Estimate both = estimate_of(model, s, {true, true}, d);
  Estimate left_only = both;
  left_only.contact = {true, false};
  LowLevelCommand cmd;
  LowLevelOutput o;
  const double fz_min = ctl.config().distribution.fz_min_N;
  const double k = ctl.config().held_limit_scale;
  auto step = [&](const Estimate& e) { (void)ctl.step(e, d, cmd, 0.0025, o); };

  step(both);
  EXPECT_TRUE(o.contact[0] && o.contact[1]);
  EXPECT_FALSE(o.held[1]);
  // Right foot unloaded, never lifted: held as a contact with bounded shear.
  step(left_only);
  EXPECT_TRUE(o.contact[1]);
  EXPECT_TRUE(o.held[1]);
  EXPECT_GE(o.wrench[1].f_W_N.z(), fz_min - 1e-9);
  const double fz = o.wrench[1].f_W_N.z();
  const double mu = k * ctl.config().distribution.mu / std::sqrt(2.0);
  EXPECT_LE(std::abs(o.wrench[1].f_W_N.x()), mu * fz + 1e-9);
  EXPECT_LE(std::abs(o.wrench[1].f_W_N.y()), mu * fz + 1e-9);
  EXPECT_LE(std::abs(o.wrench[1].tau_x_Nm), k * ctl.config().distribution.foot_half_width_m * fz + 1e-9);
  // Lifted (still loaded): swing; lift released while unloaded: still swing.
  cmd.lift = {false, true};
  step(both);
  EXPECT_FALSE(o.contact[1]);
  EXPECT_EQ(o.wrench[1].f_W_N.z(), 0.0);
  cmd.lift = {false, false};
  step(left_only);
  EXPECT_FALSE(o.contact[1]);
  EXPECT_FALSE(o.held[1]);
  EXPECT_EQ(o.tau_Nm[static_cast<std::size_t>(kActRightFootRoll)], 0.0);
  // Touchdown (loaded again): a contact; unloaded again without a lift: held.
  step(both);
  EXPECT_TRUE(o.contact[1]);
  step(left_only);
  EXPECT_TRUE(o.held[1]);
  // reset() forgets the lift.
  cmd.lift = {false, true};
  step(both);
  ctl.reset();
  cmd.lift = {false, false};
  step(left_only);
  EXPECT_TRUE(o.held[1]);
  // The old behaviour on request: the sensor alone decides.
  LowLevelConfig cfg;
  cfg.hold_unlifted_feet = false;
  LowLevelController plain(model, cfg);
  (void)plain.step(left_only, d, cmd, 0.0025, o);
  EXPECT_FALSE(o.contact[1]);
  EXPECT_FALSE(o.held[1]);
}

TEST(LowLevel, ImpossibleDemandIsFlaggedNotFatal) {
  Model model;
  LowLevelController ctl(model);
  std::mt19937_64 rng(42);
  const Sample s = random_state(rng, model, {true, false});
  Data d;
  const Estimate e = estimate_of(model, s, {true, false}, d);
  LowLevelCommand cmd;
  cmd.lift = {false, true};     // single support on the left
  cmd.cddot_x_des_mps2 = 20.0;  // far beyond friction and CoP
  LowLevelOutput o;
  EXPECT_EQ(ctl.step(e, d, cmd, 0.0025, o), Status::kInfeasible);
  EXPECT_TRUE(o.force_infeasible);
  EXPECT_TRUE(wrench_feasible(ctl.config().distribution, o.wrench[0]));
  for (double t : o.tau_Nm) EXPECT_TRUE(std::isfinite(t));
}

// ankle_joint_axes: on random stances with random ankle angles, the drive
// torques and the cross's constraint torque (along a_r x a_p) balance the
// planned ground moment (x, y and the planned yaw) on a massless foot; at a
// vertical shank and zero angles the drives get the moment's x and y.
TEST(LowLevel, AnkleJointAxesBalanceThePlannedGroundMoment) {
  Model model;
  LowLevelConfig cfg;
  cfg.ankle_joint_axes = true;
  LowLevelController ctl(model, cfg), plain(model);
  std::mt19937_64 rng(45);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 0; i < 200; ++i) {
    const Sample s = random_state(rng, model, {true, true});
    Data d;
    const Estimate e = estimate_of(model, s, {true, true}, d);
    LowLevelCommand cmd;
    cmd.cddot_x_des_mps2 = 0.5 * n01(rng);
    cmd.cddot_y_des_mps2 = 0.5 * n01(rng);
    for (double& q : cmd.ankle_q_rad) q = 0.3 * n01(rng);
    LowLevelOutput o;
    (void)ctl.step(e, d, cmd, 0.0025, o);
    for (int l = 0; l < 2; ++l) {
      const auto li = static_cast<std::size_t>(l);
      const Side sd = static_cast<Side>(l);
      const Mat3& R = d.R_WB[static_cast<std::size_t>(body_shank(sd))];
      const double qr = cmd.ankle_q_rad[2 * li];
      const Vec3 a_r = -(R * Vec3::UnitX());
      const Vec3 a_p = -(R * Vec3(0.0, std::cos(qr), -std::sin(qr)));
      EXPECT_NEAR(a_r.dot(a_p), 0.0, 1e-12);
      const Vec3 tau_g(o.wrench[li].tau_x_Nm, o.wrench[li].tau_y_Nm, o.wrench[li].tau_z_Nm);
      const Vec3 sum = tau_g + o.tau_Nm[static_cast<std::size_t>(act_foot_roll(sd))] * a_r +
                       o.tau_Nm[static_cast<std::size_t>(act_foot_pitch(sd))] * a_p;
      EXPECT_NEAR(sum.cross(a_r.cross(a_p)).norm(), 0.0, 1e-9) << "case " << i << " foot " << l;
    }
  }
  // Upright shank over a level foot: the point-foot torques.
  Sample s;
  s.q.setZero();
  s.q[0] = 1.0;
  s.q[kQTorsoPos + 2] = 0.9;
  s.u.setZero();
  Data d;
  const Estimate e = estimate_of(model, s, {true, true}, d);
  LowLevelCommand cmd;
  cmd.cddot_y_des_mps2 = 0.3;
  LowLevelOutput a, b;
  (void)ctl.step(e, d, cmd, 0.0025, a);
  (void)plain.step(e, d, cmd, 0.0025, b);
  for (std::size_t k = 8; k < 12; ++k) EXPECT_NEAR(a.tau_Nm[k], b.tau_Nm[k], 1e-6);
}

// ankle_drive_bound: on random double and single stances with random ankle
// angles and strong demands, a contact foot's drive torques stay within small
// ratings (20 / 30 N m), on the joint axes and at the point foot; without the
// bound the same demands exceed them.
TEST(LowLevel, AnkleDriveBoundKeepsTheDrivesWithinTheirRatings) {
  Model model;
  std::mt19937_64 rng(48);
  std::normal_distribution<double> n01(0, 1);
  int exceeded = 0;
  for (const bool axes : {true, false}) {
    LowLevelConfig cfg;
    cfg.ankle_joint_axes = axes;
    cfg.ankle_drive_bound = true;
    cfg.foot_roll_tau_max_Nm = 20.0;
    cfg.foot_pitch_tau_max_Nm = 30.0;
    LowLevelConfig free_cfg = cfg;
    free_cfg.ankle_drive_bound = false;
    for (int i = 0; i < 200; ++i) {
      const std::array<bool, 2> contact = {true, i % 2 == 0};
      const Sample s = random_state(rng, model, contact);
      Data d;
      const Estimate e = estimate_of(model, s, contact, d);
      LowLevelCommand cmd;
      cmd.lift = {false, !contact[1]};
      cmd.cddot_x_des_mps2 = 1.5 * n01(rng);
      cmd.cddot_y_des_mps2 = 1.5 * n01(rng);
      for (double& q : cmd.ankle_q_rad) q = 0.3 * n01(rng);
      LowLevelController ctl(model, cfg), free(model, free_cfg);
      LowLevelOutput o, of;
      // Two cycles: the second plans with the previous cycle's yaw torques.
      for (int k = 0; k < 2; ++k) {
        (void)ctl.step(e, d, cmd, 0.0025, o);
        (void)free.step(e, d, cmd, 0.0025, of);
      }
      for (int l = 0; l < 2; ++l) {
        if (!contact[static_cast<std::size_t>(l)]) continue;
        const Side sd = static_cast<Side>(l);
        const auto r = static_cast<std::size_t>(act_foot_roll(sd)),
                   p = static_cast<std::size_t>(act_foot_pitch(sd));
        EXPECT_LE(std::abs(o.tau_Nm[r]), 20.0 + 1e-9) << "case " << i;
        EXPECT_LE(std::abs(o.tau_Nm[p]), 30.0 + 1e-9) << "case " << i;
        exceeded += std::abs(of.tau_Nm[r]) > 20.0 || std::abs(of.tau_Nm[p]) > 30.0;
      }
    }
  }
  EXPECT_GT(exceeded, 50);
}

// Single support: the stance torques within the sole's cut corners and the
// CoP limits of the sensed load.
TEST(LowLevel, StanceTorquesWithinCutCornersAndSensedLoad) {
  Model model;
  LowLevelConfig cfg;
  cfg.distribution.cop_corner_sum = 1.3;
  cfg.cop_sensed_load = true;
  LowLevelController ctl(model, cfg);
  std::mt19937_64 rng(46);
  const Sample s = random_state(rng, model, {true, false});
  Data d;
  Estimate e = estimate_of(model, s, {true, false}, d);
  e.fz_filt_N = {400.0, 0.0};
  LowLevelCommand cmd;
  cmd.lift = {false, true};
  cmd.cddot_x_des_mps2 = 3.0;  // CoP beyond the heel and the side
  cmd.cddot_y_des_mps2 = 2.0;
  LowLevelOutput o;
  EXPECT_EQ(ctl.step(e, d, cmd, 0.0025, o), Status::kInfeasible);
  const double wf = cfg.distribution.cop_margin * cfg.distribution.foot_half_width_m;
  const double lf = cfg.distribution.cop_margin * cfg.distribution.foot_half_length_m;
  const double L = std::min(400.0, o.wrench[0].f_W_N.z());
  EXPECT_LE(std::abs(o.wrench[0].tau_x_Nm), wf * L + 1e-9);
  EXPECT_LE(std::abs(o.wrench[0].tau_y_Nm), lf * L + 1e-9);
  EXPECT_LE(std::abs(o.wrench[0].tau_x_Nm) / wf + std::abs(o.wrench[0].tau_y_Nm) / lf, 1.3 * L + 1e-9);
  EXPECT_GT(std::abs(o.wrench[0].tau_x_Nm) / wf + std::abs(o.wrench[0].tau_y_Nm) / lf, 1.3 * L - 1e-6);
}

TEST(LowLevel, NoHeap) {
  Model model;
  LowLevelController ctl(model);
  std::mt19937_64 rng(43);
  const Sample s = random_state(rng, model, {true, true});
  Data d;
  const Estimate e = estimate_of(model, s, {true, true}, d);
  LowLevelCommand cmd;
  LowLevelOutput o;
  stride::test::AllocGuard guard;
  for (int i = 0; i < 1000; ++i) {
    cmd.cddot_x_des_mps2 = 0.001 * i;
    (void)ctl.step(e, d, cmd, 0.0025, o);
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

}  // namespace
