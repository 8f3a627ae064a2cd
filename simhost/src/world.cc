#include "stride/simhost/world.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "stride/core/model/robot_indices.h"
#include "stride/core/model/robot_params.h"
#include "stride/simhost/robot_model.h"
#include "world_impl.h"

namespace stride::simhost {

using namespace SimTK;
namespace cm = stride::core::model;

static_assert(kNq == cm::kNq && kNu == cm::kNu);
static_assert(kUHip[0] == cm::kULeftHip && kUHip[1] == cm::kURightHip);
static_assert(kUKnee[0] == cm::kULeftKnee && kUKnee[1] == cm::kURightKnee);
static_assert(kQHip[0] == cm::kQLeftHip && kQKnee[1] == cm::kQRightKnee);
static_assert(kNumActuators == cm::kNumActuators);

namespace {

double wrapPi(double a) { return std::isfinite(a) ? std::remainder(a, 2 * Pi) : 0.0; }

// Heading of the shank about world z (its x axis projected on the ground).
double footHeading(const Rotation& R_GS) { return std::atan2(R_GS[1][0], R_GS[0][0]); }

double clampAbs(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

}  // namespace

World::Impl::Impl(const WorldConfig& c)
    : config(c), discrete(model.forces, model.matter), integ(model.system, c.step_s) {
  const double n = stride::tables::kControlPeriod_s / c.step_s;
  if (!(c.step_s > 0) || std::fabs(n - std::round(n)) > 1e-9) {
    std::fprintf(stderr, "simhost::World: step %.9g s does not divide the control period %.9g s\n",
                 c.step_s, stride::tables::kControlPeriod_s);
    std::abort();
  }
  // DiscreteForces added after realizeTopology in RobotModel(): realize again.
  model.system.realizeTopology();
  integ.setAllowInterpolation(false);
}

void World::Impl::computeContact(State& s, bool commit) {
  model.system.realize(s, Stage::Velocity);
  const ContactParams& p = config.contact;
  Vector_<SpatialVec>& body_forces = body_forces_buf;  // preallocated: no heap per step
  if (body_forces.size() != model.matter.getNumBodies()) body_forces.resize(model.matter.getNumBodies());
  body_forces.setToZero();
  for (int side = 0; side < 2; ++side) {
    FootTruth& ft = foot[side];
    ContactMemory mem = memory[side];
    const Vec3 pf = model.footPosition(s, side);
    const Vec3 vf = model.footVelocity(s, side);
    const Rotation& R = model.shank[side].getBodyRotation(s);
    const Vec3 w = model.shank[side].getBodyAngularVelocity(s);
    Vec3 f(0), tau(0);
    ft.slipping = false;
    const double depth = -pf[2];
    ft.in_contact = depth > 0;
    if (!ft.in_contact) {
      mem.anchored = false;
    } else {
      const double fz = std::max(0.0, p.k_normal_Npm * depth - p.b_normal_Nspm * vf[2]);
      if (!mem.anchored) {
        mem.anchored = true;
        mem.p0 = Vec2(pf[0], pf[1]);
        mem.psi0 = footHeading(R);
      }
      // Tangential spring-damper; on slip scale onto the cone and move the rest point
      // so that the spring-damper reproduces exactly the limited force.
      Vec2 f_t(-p.k_tangent_Npm * (pf[0] - mem.p0[0]) - p.b_tangent_Nspm * vf[0],
               -p.k_tangent_Npm * (pf[1] - mem.p0[1]) - p.b_tangent_Nspm * vf[1]);
      const double f_lim = p.mu * fz;
      const double f_mag = f_t.norm();
      if (f_mag > f_lim) {
        f_t *= (f_mag > 0 ? f_lim / f_mag : 0.0);
        mem.p0 = Vec2(pf[0] + (f_t[0] + p.b_tangent_Nspm * vf[0]) / p.k_tangent_Npm,
                      pf[1] + (f_t[1] + p.b_tangent_Nspm * vf[1]) / p.k_tangent_Npm);
        ft.slipping = true;
      }
      // Yaw friction, same construction about world z.
      const double psi = footHeading(R);
      double tz = -p.k_yaw_Nmprad * wrapPi(psi - mem.psi0) - p.b_yaw_Nmsprad * w[2];
      const double tz_lim = p.mu_yaw_m * fz;
      if (std::fabs(tz) > tz_lim) {
        tz = clampAbs(tz, tz_lim);
        mem.psi0 = wrapPi(psi + (tz + p.b_yaw_Nmsprad * w[2]) / p.k_yaw_Nmprad);
        ft.slipping = true;
      }
      // Actuated foot roll/pitch, clamped by the CoP limits (DESIGN.md section 3).
      const double tx = clampAbs(tau_cmd[cm::act_foot_roll(cm::Side(side))], p.foot_half_width_m * fz);
      const double ty = clampAbs(tau_cmd[cm::act_foot_pitch(cm::Side(side))], p.foot_half_length_m * fz);
      f = Vec3(f_t[0], f_t[1], fz);
      tau = Vec3(tx, ty, tz);
      ft.p0_W_m = {mem.p0[0], mem.p0[1]};
    }
    tau_applied[cm::act_foot_roll(cm::Side(side))] = tau[0];
    tau_applied[cm::act_foot_pitch(cm::Side(side))] = tau[1];
    for (int i = 0; i < 3; ++i) {
      ft.p_W_m[i] = pf[i];
      ft.v_W_mps[i] = vf[i];
      ft.f_W_N[i] = f[i];
      ft.tau_W_Nm[i] = tau[i];
    }
    // Force at the foot station, shifted to the shank origin (spatial force in Ground).
    const Vec3 r_W = R * footStationInShank();
    SpatialVec& F = body_forces[model.shank[side].getMobilizedBodyIndex()];
    F[0] += tau + r_W % f;
    F[1] += f;
    if (commit) memory[side] = mem;
  }
  // Push at the torso CoM.
  {
    const Vec3 fp(push[0], push[1], push[2]);
    const Vec3 r_W = model.torso.getBodyRotation(s) * RobotModel::torsoComInTorso();
    SpatialVec& F = body_forces[model.torso.getMobilizedBodyIndex()];
    F[0] += r_W % fp;
    F[1] += fp;
  }
  discrete.setAllBodyForces(s, body_forces);
}

void World::Impl::applyJointTorques(State& s) {
  Vector& f = mobility_buf;
  if (f.size() != kNu) f.resize(kNu);
  f.setToZero();
  for (int i = 0; i < kNumJointDrives; ++i) {
    f[cm::u_of_actuator(i)] = tau_cmd[i];
    tau_applied[i] = tau_cmd[i];
  }
  discrete.setAllMobilityForces(s, f);
}

void World::Impl::initialize(const State& s) {
  State st = s;
  model.system.realize(st, Stage::Position);
  for (auto& m : memory) m = ContactMemory{};
  steps = 0;
  integ.initialize(st);
  last_good = integ.getState();
  diverged = false;
  State& adv = integ.updAdvancedState();
  applyJointTorques(adv);
  computeContact(adv, false);
  truth_valid = false;
}

void World::Impl::stepOnce() {
  // Forces for this step live in the advanced State (DESIGN.md section 1: Simbody's
  // integrator keeps its own State copy; DiscreteForces written elsewhere are lost).
  State& adv = integ.updAdvancedState();
  applyJointTorques(adv);
  computeContact(adv, true);
  ++steps;
  const double t_target = double(steps) * config.step_s;
  // The first stepTo() after initialize() returns without advancing: loop until there.
  if (diverged) {  // frozen after a numerical failure (e.g. a Gimbal singularity in a fall)
    truth_valid = false;
    return;
  }
  try {
    for (int guard = 0; integ.getTime() < t_target - 1e-12 && guard < 4; ++guard) integ.stepTo(t_target);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simhost::World: integration failed at t = %.4f s, state frozen: %s\n", t_target,
                 e.what());
    diverged = true;
    integ.initialize(last_good);
  }
  if (!diverged && steps % 64 == 0) last_good = integ.getState();
  truth_valid = false;
}

void World::Impl::fillTruth() {
  State& s = integ.updAdvancedState();
  applyJointTorques(s);
  computeContact(s, false);
  model.system.realize(s, Stage::Acceleration);
  GroundTruth& g = truth;
  g.t_s = double(steps) * config.step_s;
  g.diverged = diverged;
  g.steps = steps;
  for (int i = 0; i < kNq; ++i) g.q[i] = s.getQ()[i];
  for (int i = 0; i < kNu; ++i) g.u[i] = s.getU()[i];
  const Vec3 com = model.comPosition(s), vcom = model.comVelocity(s);
  const Vec3 tcom = model.torso.findStationLocationInGround(s, RobotModel::torsoComInTorso());
  const Rotation& R = model.torso.getBodyRotation(s);
  const Quaternion quat = R.convertRotationToQuaternion();
  const Vec3 w_T = ~R * model.torso.getBodyAngularVelocity(s);
  const Vec3 p_imu(config.p_T_imu_m[0], config.p_T_imu_m[1], config.p_T_imu_m[2]);
  const Vec3 a_W = model.torso.findStationAccelerationInGround(s, p_imu);
  const Vec3 f_T = ~R * (a_W + Vec3(0, 0, stride::tables::kGravity_mps2));
  for (int i = 0; i < 3; ++i) {
    g.p_W_com_m[i] = com[i];
    g.v_W_com_mps[i] = vcom[i];
    g.p_W_torso_com_m[i] = tcom[i];
    g.omega_T_radps[i] = w_T[i];
    g.f_T_imu_mps2[i] = f_T[i];
    g.f_W_push_N[i] = push[i];
  }
  for (int i = 0; i < 4; ++i) g.quat_WT[i] = quat[i];
  g.tilt_rad = std::acos(std::max(-1.0, std::min(1.0, R[2][2])));
  g.foot = foot;
  const Vec3 top = model.torso.findStationLocationInGround(s, Vec3(0, 0, 0.6));
  for (int i = 0; i < 3; ++i) g.points_W_m[kPointTorsoTop][i] = top[i];
  for (int side = 0; side < 2; ++side) {
    const Vec3 hip = model.thigh[side].getBodyOriginLocation(s);
    const Vec3 knee = model.shank[side].getBodyOriginLocation(s);
    const int base = side == 0 ? kPointLeftHip : kPointRightHip;
    for (int i = 0; i < 3; ++i) {
      g.points_W_m[base][i] = hip[i];
      g.points_W_m[base + 1][i] = knee[i];
      g.points_W_m[base + 2][i] = foot[side].p_W_m[i];
    }
  }
  g.tau_cmd = tau_cmd;
  g.tau_applied = tau_applied;
  truth_valid = true;
}

World::World(const WorldConfig& config) : impl_(std::make_unique<Impl>(config)) {
  resetStanding();
}

World::~World() = default;

void World::reset(const std::array<double, 15>& q, const std::array<double, 14>& u) {
  Impl& I = *impl_;
  State s = I.model.system.getDefaultState();
  Vector qv(kNq), uv(kNu);
  for (int i = 0; i < kNq; ++i) qv[i] = q[i];
  for (int i = 0; i < kNu; ++i) uv[i] = u[i];
  s.updQ() = qv;
  s.updU() = uv;
  s.setTime(0.0);
  I.model.system.realize(s, Stage::Position);
  I.model.system.prescribe(s);
  I.model.system.project(s, 1e-12);  // normalises the quaternion
  I.tau_cmd.fill(0.0);
  I.tau_applied.fill(0.0);
  I.push = {0, 0, 0};
  I.initialize(s);
}

std::array<double, 15> World::standingQ(double knee_rad, double x_m, double y_m) {
  std::array<double, 15> q{};
  q[cm::kQTorsoQuatW] = 1.0;
  const double leg = cm::kThighLength_m + cm::kShankLength_m;  // equal segments: feet under hips
  const double static_deflection_m = stride::tables::kMass_kg * stride::tables::kGravity_mps2 / 2.0 /
                                     ContactParams{}.k_normal_Npm;
  q[cm::kQTorsoPos + 0] = x_m;
  q[cm::kQTorsoPos + 1] = y_m;
  q[cm::kQTorsoPos + 2] = leg * std::cos(knee_rad / 2.0) - static_deflection_m;
  for (int side = 0; side < 2; ++side) {
    q[cm::q_hip(cm::Side(side)) + 1] = -knee_rad / 2.0;
    q[cm::q_knee(cm::Side(side))] = knee_rad;
  }
  return q;
}

void World::resetStanding(double knee_rad, double x_m, double y_m) {
  reset(standingQ(knee_rad, x_m, y_m), {});
}

void World::setActuatorTorques(const std::array<double, kNumActuators>& tau) {
  for (int i = 0; i < kNumActuators; ++i) impl_->tau_cmd[i] = std::isfinite(tau[i]) ? tau[i] : 0.0;
  impl_->truth_valid = false;
}

void World::setPushForce(const std::array<double, 3>& f_W_N) {
  impl_->push = f_W_N;
  impl_->truth_valid = false;
}

void World::step(std::int64_t n_steps) {
  for (std::int64_t i = 0; i < n_steps; ++i) impl_->stepOnce();
}

void World::advance(double dt_s) { step(std::llround(dt_s / impl_->config.step_s)); }

const GroundTruth& World::truth() {
  if (!impl_->truth_valid) impl_->fillTruth();
  return impl_->truth;
}

double World::time_s() const { return double(impl_->steps) * impl_->config.step_s; }
double World::step_s() const { return impl_->config.step_s; }
const WorldConfig& World::config() const { return impl_->config; }

}  // namespace stride::simhost
