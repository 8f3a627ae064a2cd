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

double wrap_pi(double a) { return std::isfinite(a) ? std::remainder(a, 2 * Pi) : 0.0; }

// Heading of the shank about world z (its x axis projected on the ground).
double foot_heading(const Rotation& R_GS) { return std::atan2(R_GS[1][0], R_GS[0][0]); }

double clamp_abs(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

// Counter-based random numbers (splitmix64): the rough ground's corner heights.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Bouncy law: approach speeds below this count as this (a contact made at rest is then
// damped about as much as the damped law's, and the explicit step stays stable).
constexpr double kMinApproach_mps = 0.1;
// Each passive damping term (friction slope, viscous, hard-stop damper) of a joint is
// capped at this fraction of 1 / (h M^-1_ii) (M^-1 in the standing pose): together
// they stay inside the explicit step's stability limit of 2.
constexpr double kDampingCapFraction = 0.3;

// The linear Hunt-Crossley law m d'' = -k d - c d d' (d > 0 in contact) scales to
// X'' = -X - alpha X X' with alpha = c v_in / k: its restitution depends on alpha alone.
// Returns the alpha that gives restitution e (bisection on an RK4 solution of the impact).
double hunt_crossley_alpha(double e) {
  auto restitution = [](double alpha) {
    double x = 0.0, v = 1.0;
    const double dt = 1e-3;
    auto acc = [alpha](double x_, double v_) { return -x_ - alpha * x_ * v_; };
    for (int i = 0; i < 100000; ++i) {
      const double k1x = v, k1v = acc(x, v);
      const double k2x = v + 0.5 * dt * k1v, k2v = acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v);
      const double k3x = v + 0.5 * dt * k2v, k3v = acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v);
      const double k4x = v + dt * k3v, k4v = acc(x + dt * k3x, v + dt * k3v);
      const double xn = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      const double vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      if (xn <= 0.0 && i > 0) return -(v + (vn - v) * x / (x - xn));   // speed where X crosses 0
      if (1.0 + alpha * vn * (xn > 0 ? 1.0 : 0.0) <= 0.0) return 0.0;  // force would pull: ends at rest
      x = xn;
      v = vn;
    }
    return 0.0;
  };
  double lo = 0.0, hi = 50.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (restitution(mid) > e)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

GroundShape::GroundShape(const GroundConfig& c) : c_(c) {
  tan_pitch_ = std::tan(c.slope_pitch_rad);
  tan_roll_ = std::tan(c.slope_roll_rad);
}

double GroundShape::rough_corner(long i, long j) const {
  const double x = double(i) * c_.rough_cell_m;
  if (x < c_.rough_x_min_m || x > c_.rough_x_max_m) return 0.0;
  const std::uint64_t h = splitmix64(
      c_.rough_seed ^ splitmix64(std::uint64_t(i) * 0x632be59bd9b4e019ull ^ splitmix64(std::uint64_t(j))));
  const double unit = double(h >> 11) * 0x1.0p-53;  // [0, 1)
  return c_.rough_amplitude_m * (2.0 * unit - 1.0);
}

double GroundShape::base_height(double x, double y, double* dhdx, double* dhdy) const {
  double h = x * tan_pitch_ - y * tan_roll_;
  double gx = tan_pitch_, gy = -tan_roll_;
  if (c_.rough_amplitude_m > 0.0 && c_.rough_cell_m > 0.0) {
    const double cell = c_.rough_cell_m;
    const double fx = x / cell, fy = y / cell;
    const double ix = std::floor(fx), iy = std::floor(fy);
    const double tx = fx - ix, ty = fy - iy;
    const long i = long(ix), j = long(iy);
    const double r00 = rough_corner(i, j), r10 = rough_corner(i + 1, j);
    const double r01 = rough_corner(i, j + 1), r11 = rough_corner(i + 1, j + 1);
    h += (1 - tx) * (1 - ty) * r00 + tx * (1 - ty) * r10 + (1 - tx) * ty * r01 + tx * ty * r11;
    gx += ((1 - ty) * (r10 - r00) + ty * (r11 - r01)) / cell;
    gy += ((1 - tx) * (r01 - r00) + tx * (r11 - r10)) / cell;
  }
  if (dhdx != nullptr) *dhdx = gx;
  if (dhdy != nullptr) *dhdy = gy;
  return h;
}

double GroundShape::surface_height(double x, double y) const {
  double h = base_height(x, y, nullptr, nullptr);
  bool on_box = false;
  for (const GroundBoxConfig& b : c_.boxes) {
    if (std::fabs(x - b.center_xy_m[0]) >= 0.5 * b.size_xy_m[0] ||
        std::fabs(y - b.center_xy_m[1]) >= 0.5 * b.size_xy_m[1])
      continue;
    const double top = b.center_xy_m[0] * tan_pitch_ - b.center_xy_m[1] * tan_roll_ + b.height_m;
    h = on_box ? std::max(h, top) : top;
    on_box = true;
  }
  return h;
}

GroundContact GroundShape::query(const Vec3& p) const {
  GroundContact out;
  // The highest box whose volume holds p: leave by its nearest face.
  const GroundBoxConfig* best = nullptr;
  double best_top = 0.0;
  for (const GroundBoxConfig& b : c_.boxes) {
    if (std::fabs(p[0] - b.center_xy_m[0]) >= 0.5 * b.size_xy_m[0] ||
        std::fabs(p[1] - b.center_xy_m[1]) >= 0.5 * b.size_xy_m[1])
      continue;
    const double top = b.center_xy_m[0] * tan_pitch_ - b.center_xy_m[1] * tan_roll_ + b.height_m;
    if (p[2] < top && (best == nullptr || top > best_top)) {
      best = &b;
      best_top = top;
    }
  }
  if (best != nullptr) {
    const double hx = 0.5 * best->size_xy_m[0], hy = 0.5 * best->size_xy_m[1];
    const double pen[5] = {best_top - p[2], p[0] - (best->center_xy_m[0] - hx),
                           (best->center_xy_m[0] + hx) - p[0], p[1] - (best->center_xy_m[1] - hy),
                           (best->center_xy_m[1] + hy) - p[1]};
    const Vec3 normals[5] = {Vec3(0, 0, 1), Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 1, 0)};
    int k = 0;
    for (int i = 1; i < 5; ++i)
      if (pen[i] < pen[k]) k = i;
    out.depth_m = pen[k];
    out.n = normals[k];
    return out;
  }
  double gx = 0, gy = 0;
  const double h = base_height(p[0], p[1], &gx, &gy);
  const double norm = std::sqrt(1.0 + gx * gx + gy * gy);
  out.n = Vec3(-gx / norm, -gy / norm, 1.0 / norm);
  out.depth_m = (h - p[2]) / norm;
  return out;
}

World::Impl::Impl(const WorldConfig& c)
    : config(c),
      model(c.body, c.feet),
      ground(c.ground),
      discrete(model.forces, model.matter),
      integ(model.system, c.step_s) {
  const double n = stride::tables::kControlPeriod_s / c.step_s;
  if (!(c.step_s > 0) || std::fabs(n - std::round(n)) > 1e-9) {
    std::fprintf(stderr, "simhost::World: step %.9g s does not divide the control period %.9g s\n", c.step_s,
                 stride::tables::kControlPeriod_s);
    std::abort();
  }
  // DiscreteForces added after realizeTopology in RobotModel(): realize again.
  model.system.realizeTopology();
  integ.setAllowInterpolation(false);
  const double l2 = 0.5 * c.feet.sole_length_m, w2 = 0.5 * c.feet.sole_width_m;
  for (int side = 0; side < 2; ++side)
    corners_F[side] = {Vec3(l2, w2, 0), Vec3(l2, -w2, 0), Vec3(-l2, w2, 0), Vec3(-l2, -w2, 0)};
  if (c.contact.law == ContactLaw::kBouncy) hc_alpha = hunt_crossley_alpha(c.contact.restitution);
  const JointPassiveConfig& j = c.joints;
  passive_on = j.coulomb_Nm > 0 || j.viscous_Nms_per_rad > 0 || j.hard_stops;
  State s = model.system.getDefaultState();
  if (model.rigid_feet)
    for (int side = 0; side < 2; ++side) ankle_u[side] = int(model.foot[side].getFirstUIndex(s));
  if (passive_on || model.rigid_feet) {
    const auto q0 = World::standing_q(0.3);
    for (int i = 0; i < kNq; ++i) s.updQ()[i] = q0[i];
    model.system.realize(s, Stage::Position);
    Matrix m_inv;
    model.matter.calcMInv(s, m_inv);
    for (int a = 0; a < kNumJointDrives; ++a) {
      const int u = cm::u_of_actuator(a);
      damping_cap[a] = kDampingCapFraction / (c.step_s * m_inv(u, u));
    }
    for (int i = 0; i < 4 && model.rigid_feet; ++i) {
      const int u = ankle_u[i / 2] + i % 2;
      ankle_damping_cap[i] = kDampingCapFraction / (c.step_s * m_inv(u, u));
      ankle_stiffness_cap[i] = kDampingCapFraction / (c.step_s * c.step_s * m_inv(u, u));
    }
  }
}

Vec3 World::Impl::point_contact(const Vec3& p, const Vec3& v, double share, PointMemory& mem,
                                bool& in_contact, bool& slipping, Vec3& n, double& fn) const {
  const ContactParams& c = config.contact;
  const GroundContact gc = ground.query(p);
  n = gc.n;
  fn = 0.0;
  in_contact = gc.depth_m > 0;
  if (!in_contact) {
    mem.anchored = false;
    return Vec3(0);
  }
  const double vn = dot(v, n);  // > 0: leaving the surface
  if (!mem.anchored) {
    mem.anchored = true;
    mem.p0 = p;
    mem.v_in_mps = std::max(-vn, kMinApproach_mps);
  }
  const double k = share * c.k_normal_Npm, d = gc.depth_m;
  if (c.law == ContactLaw::kBouncy) {
    const double hc = hc_alpha * k / mem.v_in_mps;
    fn = std::max(0.0, k * d - hc * d * vn);
  } else {
    fn = std::max(0.0, k * d - share * c.b_normal_Nspm * vn);
  }
  // Tangential spring-damper in the surface plane to the rest point; on slip scaled onto
  // the cone and the rest point moved so that it gives exactly the limited force.
  const double kt = share * c.k_tangent_Npm, bt = share * c.b_tangent_Nspm;
  const Vec3 vt = v - vn * n;
  Vec3 dp = p - mem.p0;
  dp -= dot(dp, n) * n;
  Vec3 ft = -kt * dp - bt * vt;
  const double lim = c.mu * fn, mag = ft.norm();
  if (mag > lim) {
    ft *= (mag > 0 ? lim / mag : 0.0);
    mem.p0 = p + (ft + bt * vt) / kt;
    slipping = true;
  }
  return fn * n + ft;
}

void World::Impl::point_foot_contact(State& s, int side, bool commit, Vector_<SpatialVec>& body_forces) {
  const ContactParams& p = config.contact;
  FootTruth& ft = foot[side];
  PointMemory pm = point_memory[side];
  ContactMemory mem = memory[side];
  const Vec3 pf = model.foot_position(s, side);
  const Vec3 vf = model.foot_velocity(s, side);
  const Rotation& R = model.shank[side].getBodyRotation(s);
  const Vec3 w = model.shank[side].getBodyAngularVelocity(s);
  bool in_contact = false, slipping = false;
  Vec3 n(0, 0, 1);
  double fn = 0.0;
  const Vec3 f = point_contact(pf, vf, 1.0, pm, in_contact, slipping, n, fn);
  Vec3 tau(0);
  ft.cop_W_m = {pf[0], pf[1], pf[2]};
  if (!in_contact) {
    mem.anchored = false;
  } else {
    if (!mem.anchored) {
      mem.anchored = true;
      mem.psi0 = foot_heading(R);
    }
    // Yaw friction about the surface normal (heading measured about Ground z).
    const double psi = foot_heading(R);
    double tz = -p.k_yaw_Nmprad * wrap_pi(psi - mem.psi0) - p.b_yaw_Nmsprad * dot(w, n);
    const double tz_lim = p.mu_yaw_m * fn;
    if (std::fabs(tz) > tz_lim) {
      tz = clamp_abs(tz, tz_lim);
      mem.psi0 = wrap_pi(psi + (tz + p.b_yaw_Nmsprad * dot(w, n)) / p.k_yaw_Nmprad);
      slipping = true;
    }
    const double tx = clamp_abs(tau_cmd[cm::act_foot_roll(cm::Side(side))], p.foot_half_width_m * fn);
    const double ty = clamp_abs(tau_cmd[cm::act_foot_pitch(cm::Side(side))], p.foot_half_length_m * fn);
    tau = Vec3(tx, ty, 0) + tz * n;
    ft.p0_W_m = {pm.p0[0], pm.p0[1]};
    if (fn > 0) ft.cop_W_m = {pf[0] - ty / fn, pf[1] + tx / fn, pf[2]};
  }
  ft.in_contact = in_contact;
  ft.slipping = slipping;
  ft.corners_in_contact = in_contact ? 1 : 0;
  tau_applied[cm::act_foot_roll(cm::Side(side))] = tau[0];
  tau_applied[cm::act_foot_pitch(cm::Side(side))] = tau[1];
  for (int i = 0; i < 3; ++i) {
    ft.p_W_m[i] = pf[i];
    ft.v_W_mps[i] = vf[i];
    ft.f_W_N[i] = f[i];
    ft.tau_W_Nm[i] = tau[i];
    ft.n_W[i] = n[i];
  }
  const Vec3 r_W = R * model.foot_station_S[side];
  SpatialVec& F = body_forces[model.shank[side].getMobilizedBodyIndex()];
  F[0] += tau + r_W % f;
  F[1] += f;
  if (commit) {
    memory[side] = mem;
    point_memory[side] = pm;
  }
}

void World::Impl::rigid_foot_contact(State& s, int side, bool commit, Vector_<SpatialVec>& body_forces) {
  const MobilizedBody& fb = model.foot[side];
  FootTruth& ft = foot[side];
  const Vec3 pa = fb.getBodyOriginLocation(s);
  const Vec3 va = fb.getBodyOriginVelocity(s);
  const Rotation& R = fb.getBodyRotation(s);
  Vec3 f_sum(0), tau_sum(0), n_sum(0), cop_num(0), p0_sum(0);
  double fn_sum = 0.0;
  int touching = 0, anchored = 0;
  bool slipping = false;
  for (int c = 0; c < 4; ++c) {
    PointMemory m = corner_memory[side][c];
    const Vec3 r = R * corners_F[side][c];
    const Vec3 pc = pa + r;
    const Vec3 vc = fb.findStationVelocityInGround(s, corners_F[side][c]);
    bool in_contact = false;
    Vec3 n(0, 0, 1);
    double fn = 0.0;
    const Vec3 f = point_contact(pc, vc, 0.25, m, in_contact, slipping, n, fn);
    if (in_contact) {
      ++touching;
      n_sum += n;
      cop_num += fn * pc;
      fn_sum += fn;
      ++anchored;
      p0_sum += m.p0;
    }
    f_sum += f;
    tau_sum += r % f;
    if (commit) corner_memory[side][c] = m;
  }
  SpatialVec& F = body_forces[fb.getMobilizedBodyIndex()];
  F[0] += tau_sum;
  F[1] += f_sum;
  ft.in_contact = touching > 0;
  ft.slipping = slipping;
  ft.corners_in_contact = touching;
  const Vec3 n = touching > 0 ? n_sum / n_sum.norm() : ground.query(pa).n;
  const Vec3 cop = fn_sum > 0 ? cop_num / fn_sum : pa;
  const Vec3 z_F = R * Vec3(0, 0, 1);
  for (int i = 0; i < 3; ++i) ft.sole_z_W[i] = z_F[i];
  for (int i = 0; i < 3; ++i) {
    ft.p_W_m[i] = pa[i];
    ft.v_W_mps[i] = va[i];
    ft.f_W_N[i] = f_sum[i];
    ft.tau_W_Nm[i] = tau_sum[i];
    ft.n_W[i] = n[i];
    ft.cop_W_m[i] = cop[i];
  }
  if (anchored > 0) ft.p0_W_m = {p0_sum[0] / anchored, p0_sum[1] / anchored};
}

double World::Impl::passive_torque(const State& s, int a) const {
  const JointPassiveConfig& j = config.joints;
  const int u = cm::u_of_actuator(a);
  const double q = s.getQ()[u + 1], qd = s.getU()[u];  // a leg joint's q index is its u index + 1
  const double cap = damping_cap[a];
  double tau = 0.0;
  if (j.coulomb_Nm > 0) {
    const double vs = std::max(j.coulomb_smoothing_radps, j.coulomb_Nm / cap);
    tau -= j.coulomb_Nm * std::tanh(qd / vs);
  }
  if (j.viscous_Nms_per_rad > 0) tau -= std::min(j.viscous_Nms_per_rad, cap) * qd;
  if (j.hard_stops) {
    const double k = j.hard_stop_stiffness_Nm_per_rad, b = std::min(j.hard_stop_damping_Nms_per_rad, cap);
    if (q > kJointStopMax_rad[a])
      tau -= std::max(0.0, k * (q - kJointStopMax_rad[a]) + b * qd);
    else if (q < kJointStopMin_rad[a])
      tau += std::max(0.0, k * (kJointStopMin_rad[a] - q) - b * qd);
  }
  return tau;
}

double World::Impl::ankle_stop_torque(const State& s, int i) const {
  const JointPassiveConfig& j = config.joints;
  const double q = model.foot[i / 2].getOneQ(s, i % 2), qd = model.foot[i / 2].getOneU(s, i % 2);
  const double lim = i % 2 == 0 ? kAnkleRollStop_rad : kAnklePitchStop_rad;
  const double k = std::min(j.hard_stop_stiffness_Nm_per_rad, ankle_stiffness_cap[i]);
  const double b = std::min(j.hard_stop_damping_Nms_per_rad, ankle_damping_cap[i]);
  if (q > lim) return -std::max(0.0, k * (q - lim) + b * qd);
  if (q < -lim) return std::max(0.0, k * (-lim - q) - b * qd);
  return 0.0;
}

void World::Impl::level_feet(State& s) const {
  if (!model.rigid_feet) return;
  const Rotation flip(Pi, ZAxis);
  for (int side = 0; side < 2; ++side) {
    model.system.realize(s, Stage::Position);
    const Rotation& R_GS = model.shank[side].getBodyRotation(s);
    const Vec3 n = ground.query(model.foot_position(s, side)).n;
    const Vec3 x_S = R_GS * Vec3(1, 0, 0);
    Vec3 x = x_S - dot(x_S, n) * n;
    if (x.norm() < 1e-9) x = Vec3(1, 0, 0) - n[0] * n;
    const Rotation R_GF(UnitVec3(n), ZAxis, x, XAxis);
    const Rotation R_FM = ~flip * (~R_GS * R_GF) * flip;
    model.foot[side].setQToFitRotation(s, R_FM);
    model.foot[side].setUToFitAngularVelocity(s, Vec3(0));
  }
  model.system.realize(s, Stage::Position);
}

double World::Impl::max_foot_depth(const State& s) const {
  double d = -1e9;
  for (int side = 0; side < 2; ++side) {
    if (!model.rigid_feet) {
      d = std::max(d, ground.query(model.foot_position(s, side)).depth_m);
      continue;
    }
    for (const Vec3& c : corners_F[side])
      d = std::max(d, ground.query(model.foot[side].findStationLocationInGround(s, c)).depth_m);
  }
  return d;
}

void World::Impl::compute_contact(State& s, bool commit) {
  model.system.realize(s, Stage::Velocity);
  Vector_<SpatialVec>& body_forces = body_forces_buf;  // preallocated: no heap per step
  if (body_forces.size() != model.matter.getNumBodies()) body_forces.resize(model.matter.getNumBodies());
  body_forces.setToZero();
  for (int side = 0; side < 2; ++side) {
    if (model.rigid_feet)
      rigid_foot_contact(s, side, commit, body_forces);
    else
      point_foot_contact(s, side, commit, body_forces);
  }
  // Push at the torso CoM.
  {
    const Vec3 fp(push[0], push[1], push[2]);
    const Vec3 r_W = model.torso.getBodyRotation(s) * model.torso_com_T;
    SpatialVec& F = body_forces[model.torso.getMobilizedBodyIndex()];
    F[0] += r_W % fp;
    F[1] += fp;
  }
  discrete.setAllBodyForces(s, body_forces);
}

void World::Impl::apply_joint_torques(State& s) {
  Vector& f = mobility_buf;
  const int nu = s.getNU();
  if (f.size() != nu) f.resize(nu);
  f.setToZero();
  for (int i = 0; i < kNumJointDrives; ++i) {
    f[cm::u_of_actuator(i)] = tau_cmd[i];
    tau_applied[i] = tau_cmd[i];
  }
  if (passive_on) {
    for (int i = 0; i < kNumJointDrives; ++i) {
      tau_passive[i] = passive_torque(s, i);
      f[cm::u_of_actuator(i)] += tau_passive[i];
    }
  }
  // Rigid feet: the ankle drives' torques act between shank and foot.
  if (model.rigid_feet) {
    for (int side = 0; side < 2; ++side) {
      const int roll = cm::act_foot_roll(cm::Side(side)), pitch = cm::act_foot_pitch(cm::Side(side));
      f[ankle_u[side]] = tau_cmd[roll] + ankle_stop_torque(s, 2 * side);
      f[ankle_u[side] + 1] = tau_cmd[pitch] + ankle_stop_torque(s, 2 * side + 1);
      tau_applied[roll] = tau_cmd[roll];
      tau_applied[pitch] = tau_cmd[pitch];
    }
  }
  discrete.setAllMobilityForces(s, f);
}

void World::Impl::initialize(const State& s) {
  State st = s;
  model.system.realize(st, Stage::Position);
  for (auto& m : memory) m = ContactMemory{};
  for (auto& m : point_memory) m = PointMemory{};
  for (auto& side : corner_memory)
    for (auto& m : side) m = PointMemory{};
  steps = 0;
  integ.initialize(st);
  state = integ.getState();
  // The options of the integrator's own per-step projection (IntegratorRep's
  // localProjectQAndQErrEstNoThrow / localProjectUAndUErrEstNoThrow, defaults).
  project_options = ProjectOptions();
  project_options.setRequiredAccuracy(integ.getConstraintToleranceInUse());
  project_options.setProjectionLimit(Infinity);
  project_options.setOption(ProjectOptions::LocalOnly);
  project_options.setOption(ProjectOptions::DontThrow);
  clock_s = state.getTime();
  last_good_t = clock_s;
  last_good_q = state.getQ();
  last_good_u = state.getU();
  diverged = false;
  apply_joint_torques(state);
  compute_contact(state, false);
  truth_valid = false;
}

void World::Impl::semi_explicit_euler_step(double t1) {
  const MultibodySystem& system = model.system;
  State& s = state;
  // The derivatives at the start of the step, with this step's forces.
  system.realize(s, Stage::Acceleration);
  s.autoUpdateDiscreteVariables();
  const double t0 = clock_s, h = t1 - t0;
  clock_s = t1;
  const int nq = s.getNQ(), nu = s.getNU();
  q0_buf = s.getQ();
  // u1 = u0 + h udot0; the state stays realized to Position at q0, which is what N needs.
  {
    const Vector& udot0 = s.getUDot();
    Vector& u = s.updU();
    for (int i = 0; i < nu; ++i) u[i] = u[i] + h * udot0[i];
  }
  if (qdot_buf.size() != nq) qdot_buf.resize(nq);
  system.multiplyByN(s, s.getU(), qdot_buf);  // qdot(q0, u1)
  {
    Vector& q = s.updQ();
    for (int i = 0; i < nq; ++i) q[i] = q0_buf[i] + h * qdot_buf[i];
  }
  // The model has no prescribed motion (the integrator's prescribeQ/prescribeU are no-ops).
  system.realize(s, Stage::Position);
  ProjectResults results;
  system.projectQ(s, no_err_est, project_options, results);
  if (results.getExitStatus() != ProjectResults::Succeeded)
    return;  // accepted as is (fixed step, no error control)
  system.realize(s, Stage::Velocity);
  ProjectResults u_results;
  system.projectU(s, no_err_est, project_options, u_results);
}

void World::Impl::restore_last_good() {
  State st = state;
  st.updQ() = last_good_q;
  st.updU() = last_good_u;
  integ.initialize(st);
  state = integ.getState();
  clock_s = last_good_t;
}

void World::Impl::step_once() {
  // Forces for this step live in the integrated State's DiscreteForces (DESIGN.md section 1).
  State& adv = state;
  apply_joint_torques(adv);
  compute_contact(adv, true);
  ++steps;
  const double t_target = double(steps) * config.step_s;
  if (diverged) {  // frozen after a numerical failure (e.g. a Gimbal singularity in a fall)
    truth_valid = false;
    return;
  }
  try {
    if (clock_s < t_target - 1e-12) semi_explicit_euler_step(t_target);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simhost::World: integration failed at t = %.4f s, state frozen: %s\n", t_target,
                 e.what());
    diverged = true;
    restore_last_good();
  }
  if (!diverged && steps % 64 == 0) {
    last_good_t = clock_s;
    last_good_q = state.getQ();
    last_good_u = state.getU();
  }
  truth_valid = false;
}

void World::Impl::fill_truth() {
  State& s = state;
  apply_joint_torques(s);
  compute_contact(s, false);
  model.system.realize(s, Stage::Acceleration);
  GroundTruth& g = truth;
  g.t_s = double(steps) * config.step_s;
  g.diverged = diverged;
  g.steps = steps;
  for (int i = 0; i < kNq; ++i) g.q[i] = s.getQ()[i];
  for (int i = 0; i < kNu; ++i) g.u[i] = s.getU()[i];
  const Vec3 com = model.com_position(s), vcom = model.com_velocity(s);
  const Vec3 tcom = model.torso.findStationLocationInGround(s, model.torso_com_T);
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
  g.tau_passive_Nm = tau_passive;
  if (model.rigid_feet) {
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < 2; ++i) {
        g.ankle_q_rad[side][i] = model.foot[side].getOneQ(s, i);
        g.ankle_u_radps[side][i] = model.foot[side].getOneU(s, i);
      }
  }
  truth_valid = true;
}

World::World(const WorldConfig& config) : impl_(std::make_unique<Impl>(config)) { reset_standing(); }

World::~World() = default;

void World::reset(const std::array<double, 15>& q, const std::array<double, 14>& u) {
  Impl& I = *impl_;
  State s = I.model.system.getDefaultState();
  if (!I.model.rigid_feet) {
    Vector qv(kNq), uv(kNu);
    for (int i = 0; i < kNq; ++i) qv[i] = q[i];
    for (int i = 0; i < kNu; ++i) uv[i] = u[i];
    s.updQ() = qv;
    s.updU() = uv;
  } else {  // the ankle coordinates follow the 15 q / 14 u
    for (int i = 0; i < kNq; ++i) s.updQ()[i] = q[i];
    for (int i = 0; i < kNu; ++i) s.updU()[i] = u[i];
  }
  s.setTime(0.0);
  I.model.system.realize(s, Stage::Position);
  if (I.model.rigid_feet) I.level_feet(s);
  if (I.config.fit_feet_on_reset) {
    const double static_depth_m = I.model.matter.calcSystemMass(s) * stride::tables::kGravity_mps2 / 2.0 /
                                  I.config.contact.k_normal_Npm;
    s.updQ()[cm::kQTorsoPos + 2] += I.max_foot_depth(s) - static_depth_m;
    I.model.system.realize(s, Stage::Position);
  }
  I.model.system.prescribe(s);
  I.model.system.project(s, 1e-12);  // normalises the quaternion
  I.tau_cmd.fill(0.0);
  I.tau_applied.fill(0.0);
  I.push = {0, 0, 0};
  I.initialize(s);
}

std::array<double, 15> World::standing_q(double knee_rad, double x_m, double y_m) {
  std::array<double, 15> q{};
  q[cm::kQTorsoQuatW] = 1.0;
  const double leg = cm::kThighLength_m + cm::kShankLength_m;  // equal segments: feet under hips
  const double static_deflection_m =
      stride::tables::kMass_kg * stride::tables::kGravity_mps2 / 2.0 / ContactParams{}.k_normal_Npm;
  q[cm::kQTorsoPos + 0] = x_m;
  q[cm::kQTorsoPos + 1] = y_m;
  q[cm::kQTorsoPos + 2] = leg * std::cos(knee_rad / 2.0) - static_deflection_m;
  for (int side = 0; side < 2; ++side) {
    q[cm::q_hip(cm::Side(side)) + 1] = -knee_rad / 2.0;
    q[cm::q_knee(cm::Side(side))] = knee_rad;
  }
  return q;
}

void World::reset_standing(double knee_rad, double x_m, double y_m) {
  reset(standing_q(knee_rad, x_m, y_m), {});
}

void World::set_actuator_torques(const std::array<double, kNumActuators>& tau) {
  for (int i = 0; i < kNumActuators; ++i) impl_->tau_cmd[i] = std::isfinite(tau[i]) ? tau[i] : 0.0;
  impl_->truth_valid = false;
}

void World::set_push_force(const std::array<double, 3>& f_W_N) {
  impl_->push = f_W_N;
  impl_->truth_valid = false;
}

void World::step(std::int64_t n_steps) {
  for (std::int64_t i = 0; i < n_steps; ++i) impl_->step_once();
}

void World::advance(double dt_s) { step(std::llround(dt_s / impl_->config.step_s)); }

const GroundTruth& World::truth() {
  if (!impl_->truth_valid) impl_->fill_truth();
  return impl_->truth;
}

void World::generalized_state(std::array<double, 15>* q, std::array<double, 14>* u) const {
  const State& s = impl_->state;
  for (int i = 0; i < kNq; ++i) (*q)[i] = s.getQ()[i];
  for (int i = 0; i < kNu; ++i) (*u)[i] = s.getU()[i];
}

std::int64_t World::steps() const { return impl_->steps; }

double World::ground_height_m(double x_m, double y_m) const { return impl_->ground.surface_height(x_m, y_m); }

double World::time_s() const { return double(impl_->steps) * impl_->config.step_s; }
double World::step_s() const { return impl_->config.step_s; }
const WorldConfig& World::config() const { return impl_->config; }

}  // namespace stride::simhost
