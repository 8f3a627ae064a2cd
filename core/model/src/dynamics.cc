// Fixed-size rigid-body dynamics of the 14-DoF robot.
//
// Spatial vectors are world-frame Pluecker coordinates at the world origin O,
// angular part first: a motion V = [omega; v_O] (v_O is the velocity of the
// body-fixed point that is at O right now), a force F = [n_O; f]. Working in
// one frame needs no coordinate transforms between bodies: V_child = V_parent
// + S u_joint with S the joint's world-frame axes, and the composite inertias
// are plain sums. The Gimbal hip is three revolutes in a row (X, then the
// rotated Y, then the rotated Z) with massless links in between, which is what
// Simbody's body-fixed X-Y-Z Gimbal with u = qdot is.
#include "stride/core/model/dynamics.h"

#include <cmath>

namespace stride::core::model {
namespace {

// Spatial inertia in the compact form (m, h = m c, I_O about the origin).
struct SpatialInertia {
  double m = 0.0;
  Vec3 h = Vec3::Zero();
  Mat3 I = Mat3::Zero();
  void add(const SpatialInertia& o) {
    m += o.m;
    h += o.h;
    I += o.I;
  }
  [[nodiscard]] Vec6 apply(const Vec6& V) const {
    const Vec3 w = V.head<3>();
    const Vec3 v = V.tail<3>();
    Vec6 F;
    F.head<3>() = I * w + h.cross(v);
    F.tail<3>() = m * v - h.cross(w);
    return F;
  }
};

// Motion cross product V x M.
Vec6 crm(const Vec6& V, const Vec6& Mv) {
  Vec6 r;
  r.head<3>() = V.head<3>().cross(Mv.head<3>());
  r.tail<3>() = V.head<3>().cross(Mv.tail<3>()) + V.tail<3>().cross(Mv.head<3>());
  return r;
}
// Force cross product V x* F.
Vec6 crf(const Vec6& V, const Vec6& F) {
  Vec6 r;
  r.head<3>() = V.head<3>().cross(F.head<3>()) + V.tail<3>().cross(F.tail<3>());
  r.tail<3>() = V.head<3>().cross(F.tail<3>());
  return r;
}
Vec6 revolute_axis(const Vec3& a, const Vec3& p) {
  Vec6 s;
  s.head<3>() = a;
  s.tail<3>() = p.cross(a);
  return s;
}
Mat3 rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Mat3 rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Mat3 rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Body that each generalized speed moves (its joint's child).
constexpr int kDofBody[kNu] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 2, 3, 3, 3, 4};
// True when body a is b or an ancestor of b.
constexpr bool supports(int a, int b) {
  while (b >= 0) {
    if (a == b) return true;
    b = kBodyParent[b];
  }
  return false;
}
constexpr int kLastDof[kNumBodies] = {5, 8, 9, 12, 13};  // last dof of each body's joint

SpatialInertia body_inertia(const Model& model, const Data& d, int b) {
  const BodyParams& bp = model.body[static_cast<std::size_t>(b)];
  const Vec3& c = d.c_WB_m[static_cast<std::size_t>(b)];
  const Mat3& R = d.R_WB[static_cast<std::size_t>(b)];
  SpatialInertia si;
  si.m = bp.mass_kg;
  si.h = bp.mass_kg * c;
  si.I = R * bp.inertia_B_kgm2 * R.transpose() +
         bp.mass_kg * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
  return si;
}

// Point velocity Jacobian of a world point p moving with body b.
void point_jacobian(const Data& d, int b, const Vec3& p, Jac3& J) {
  for (int k = 0; k < kNu; ++k) {
    if (supports(kDofBody[k], b)) {
      J.col(k) = d.S.col(k).tail<3>() + d.S.col(k).head<3>().cross(p);
    } else {
      J.col(k).setZero();
    }
  }
}
Vec3 point_velocity(const Vec6& V, const Vec3& p) { return V.tail<3>() + V.head<3>().cross(p); }
Vec3 point_accel(const Vec6& V, const Vec6& A, const Vec3& p) {
  return A.tail<3>() + A.head<3>().cross(p) + V.head<3>().cross(point_velocity(V, p));
}

}  // namespace

Mat3 gimbal_rotation(double a, double b, double c) noexcept { return rot_x(a) * rot_y(b) * rot_z(c); }

Model::Model() noexcept {
  auto diag = [](const SegmentParams& s) {
    Mat3 I = Mat3::Zero();
    I(0, 0) = s.inertia_kgm2[0];
    I(1, 1) = s.inertia_kgm2[1];
    I(2, 2) = s.inertia_kgm2[2];
    return I;
  };
  body[kBodyTorso] = {kTorso.mass_kg, Vec3(0, 0, kTorso.com_z_m), diag(kTorso), Vec3::Zero()};
  body[kBodyLeftThigh] = {kThigh.mass_kg, Vec3(0, 0, kThigh.com_z_m), diag(kThigh),
                          Vec3(0, kHipHalfWidth_m, 0)};
  body[kBodyRightThigh] = {kThigh.mass_kg, Vec3(0, 0, kThigh.com_z_m), diag(kThigh),
                           Vec3(0, -kHipHalfWidth_m, 0)};
  body[kBodyLeftShank] = {kShank.mass_kg, Vec3(0, 0, kShank.com_z_m), diag(kShank),
                          Vec3(0, 0, -kThighLength_m)};
  body[kBodyRightShank] = body[kBodyLeftShank];
  total_mass_kg = kTotalMass_kg;
  gravity_W_mps2 = Vec3(0, 0, -stride::tables::kGravity_mps2);
  p_shank_foot_m = Vec3(0, 0, kFootPointZ_m);
}

namespace {

// The kinematic chain: d.q (quaternion normalized), d.u, every body's R_WB,
// p_WB_m, motion axes S and spatial velocity V_WB; with `accel` also A0_WB.
// Shared by forward_kinematics and feet_kinematics, so that both compute the
// feet from the same operations (bit for bit).
void chain(const Model& model, const VecQ& q, const VecU& u, Data& d, bool accel) noexcept {
  d.q = q;
  d.u = u;
  Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  quat.normalize();
  d.q[0] = quat.w();
  d.q[1] = quat.x();
  d.q[2] = quat.y();
  d.q[3] = quat.z();

  // Torso (Free): u = [omega_W; v_W of the origin].
  const Vec3 p0 = q.segment<3>(kQTorsoPos);
  const Vec3 w0 = u.segment<3>(kUTorsoAngVel);
  const Vec3 v0 = u.segment<3>(kUTorsoLinVel);
  d.R_WB[kBodyTorso] = quat.toRotationMatrix();
  d.p_WB_m[kBodyTorso] = p0;
  for (int i = 0; i < 3; ++i) {
    const Vec3 e = Vec3::Unit(i);
    d.S.col(i) = revolute_axis(e, p0);
    d.S.col(3 + i) << 0, 0, 0, e;
  }
  d.V_WB[kBodyTorso] << w0, v0 + p0.cross(w0);
  if (accel) d.A0_WB[kBodyTorso] << 0, 0, 0, v0.cross(w0);

  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Side s = static_cast<Side>(leg);
    const auto th = static_cast<std::size_t>(body_thigh(s));
    const auto sh = static_cast<std::size_t>(body_shank(s));
    const int qh = q_hip(s), uh = u_hip(s);
    // Hip: X about the torso's x, Y about the once-rotated y, Z about the thigh's z.
    const Mat3& R0 = d.R_WB[kBodyTorso];
    const Vec3 p_hip = p0 + R0 * model.body[th].p_P_joint_m;
    const Mat3 R1 = R0 * rot_x(q[qh]);
    const Mat3 R2 = R1 * rot_y(q[qh + 1]);
    d.R_WB[th] = R2 * rot_z(q[qh + 2]);
    d.p_WB_m[th] = p_hip;
    d.S.col(uh) = revolute_axis(R0.col(0), p_hip);
    d.S.col(uh + 1) = revolute_axis(R1.col(1), p_hip);
    d.S.col(uh + 2) = revolute_axis(d.R_WB[th].col(2), p_hip);
    Vec6 V = d.V_WB[kBodyTorso];
    Vec6 A = accel ? d.A0_WB[kBodyTorso] : Vec6::Zero();
    for (int k = 0; k < 3; ++k) {
      const Vec6 Su = d.S.col(uh + k) * u[uh + k];
      if (accel) A += crm(V, Su);
      V += Su;
    }
    d.V_WB[th] = V;
    if (accel) d.A0_WB[th] = A;
    // Knee: pitch about the thigh's y at the thigh's end.
    const int qk = q_knee(s), uk = u_knee(s);
    const Vec3 p_knee = p_hip + d.R_WB[th] * model.body[sh].p_P_joint_m;
    d.R_WB[sh] = d.R_WB[th] * rot_y(q[qk]);
    d.p_WB_m[sh] = p_knee;
    d.S.col(uk) = revolute_axis(d.R_WB[th].col(1), p_knee);
    const Vec6 Su = d.S.col(uk) * u[uk];
    if (accel) d.A0_WB[sh] = A + crm(V, Su);
    d.V_WB[sh] = V + Su;
  }
}

// Foot point of leg `leg` and its velocity (both kinematics functions).
void foot_point(const Model& model, Data& d, int leg) noexcept {
  const auto l = static_cast<std::size_t>(leg);
  const auto shi = static_cast<std::size_t>(body_shank(static_cast<Side>(leg)));
  d.p_W_foot_m[l] = d.p_WB_m[shi] + d.R_WB[shi] * model.p_shank_foot_m;
  d.v_W_foot_mps[l] = point_velocity(d.V_WB[shi], d.p_W_foot_m[l]);
}

}  // namespace

void feet_kinematics(const Model& model, const VecQ& q, const VecU& u, Data& d) noexcept {
  chain(model, q, u, d, false);
  for (int leg = 0; leg < kNumLegs; ++leg) foot_point(model, d, leg);
}

void forward_kinematics(const Model& model, const VecQ& q, const VecU& u, Data& d) noexcept {
  chain(model, q, u, d, true);

  // CoMs, whole-body CoM and its Jacobian, angular momentum.
  d.com_W_m.setZero();
  d.J_com.setZero();
  d.Jdotu_com_mps2.setZero();
  Jac3 Jp;
  for (int b = 0; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    const double m = model.body[bi].mass_kg;
    d.c_WB_m[bi] = d.p_WB_m[bi] + d.R_WB[bi] * model.body[bi].com_B_m;
    d.com_W_m += m * d.c_WB_m[bi];
    point_jacobian(d, b, d.c_WB_m[bi], Jp);
    d.J_com += m * Jp;
    d.Jdotu_com_mps2 += m * point_accel(d.V_WB[bi], d.A0_WB[bi], d.c_WB_m[bi]);
  }
  const double inv_m = 1.0 / model.total_mass_kg;
  d.com_W_m *= inv_m;
  d.J_com *= inv_m;
  d.Jdotu_com_mps2 *= inv_m;
  d.comdot_W_mps = d.J_com * u;
  d.L_com_W.setZero();
  for (int b = 0; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    const Mat3& R = d.R_WB[bi];
    const Vec3 w = d.V_WB[bi].head<3>();
    const Vec3 vc = point_velocity(d.V_WB[bi], d.c_WB_m[bi]);
    d.L_com_W += R * (model.body[bi].inertia_B_kgm2 * (R.transpose() * w)) +
                 model.body[bi].mass_kg * (d.c_WB_m[bi] - d.com_W_m).cross(vc);
  }

  // Feet.
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const auto l = static_cast<std::size_t>(leg);
    const int sh = body_shank(static_cast<Side>(leg));
    const auto shi = static_cast<std::size_t>(sh);
    foot_point(model, d, leg);
    const Vec3& pf = d.p_W_foot_m[l];
    point_jacobian(d, sh, pf, d.J_foot[l]);
    for (int k = 0; k < kNu; ++k) {
      d.Jw_shank[l].col(k) = supports(kDofBody[k], sh) ? Vec3(d.S.col(k).head<3>()) : Vec3::Zero();
    }
    d.Jdotu_foot_mps2[l] = point_accel(d.V_WB[shi], d.A0_WB[shi], pf);
    d.Jdotu_shank_radps2[l] = d.A0_WB[shi].head<3>();
  }
}

void mass_matrix(const Model& model, Data& d) noexcept {
  std::array<SpatialInertia, kNumBodies> Ic;
  for (int b = 0; b < kNumBodies; ++b) Ic[static_cast<std::size_t>(b)] = body_inertia(model, d, b);
  for (int b = kNumBodies - 1; b > 0; --b) {
    Ic[static_cast<std::size_t>(kBodyParent[b])].add(Ic[static_cast<std::size_t>(b)]);
  }
  for (int k = 0; k < kNu; ++k) {
    const int b = kDofBody[k];
    const Vec6 F = Ic[static_cast<std::size_t>(b)].apply(d.S.col(k));
    for (int l = 0; l <= k; ++l) {
      if (supports(kDofBody[l], b)) {
        const double v = d.S.col(l).dot(F);
        d.M(k, l) = v;
        d.M(l, k) = v;
      } else {
        d.M(k, l) = 0.0;
        d.M(l, k) = 0.0;
      }
    }
  }
}

namespace {
VecU rnea(const Model& model, const Data& d, const VecU* udot) {
  Vec6 a_grav;
  a_grav << 0, 0, 0, -model.gravity_W_mps2;
  std::array<Vec6, kNumBodies> F;
  for (int b = 0; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    Vec6 A = d.A0_WB[bi] + a_grav;
    if (udot != nullptr) {
      for (int k = 0; k <= kLastDof[b]; ++k) {
        if (supports(kDofBody[k], b)) A += d.S.col(k) * (*udot)[k];
      }
    }
    const SpatialInertia I = body_inertia(model, d, b);
    F[bi] = I.apply(A) + crf(d.V_WB[bi], I.apply(d.V_WB[bi]));
  }
  for (int b = kNumBodies - 1; b > 0; --b)
    F[static_cast<std::size_t>(kBodyParent[b])] += F[static_cast<std::size_t>(b)];
  VecU tau;
  for (int k = 0; k < kNu; ++k) tau[k] = d.S.col(k).dot(F[static_cast<std::size_t>(kDofBody[k])]);
  return tau;
}
}  // namespace

void bias_forces(const Model& model, Data& d) noexcept { d.h = rnea(model, d, nullptr); }

VecU inverse_dynamics(const Model& model, const Data& d, const VecU& udot) noexcept {
  return rnea(model, d, &udot);
}

}  // namespace stride::core::model
