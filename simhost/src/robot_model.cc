#include "stride/simhost/robot_model.h"

#include "stride/core/model/robot_params.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

namespace params = stride::core::model;
using namespace SimTK;

namespace {

// A segment body: mass, CoM, central principal inertia shifted to the body origin
// (MassProperties takes the inertia about the body origin).
MassProperties segment_mass_properties(const SegmentConfig& p) {
  const Vec3 com(p.com_m[0], p.com_m[1], p.com_m[2]);
  const Inertia central(Vec3(p.inertia_kgm2[0], p.inertia_kgm2[1], p.inertia_kgm2[2]));
  return MassProperties(p.mass_kg, com, central.shiftFromMassCenter(com, p.mass_kg));
}

constexpr bool same_segment(const SegmentConfig& a, const params::SegmentParams& b) {
  return a.mass_kg == b.mass_kg && a.com_m[0] == 0.0 && a.com_m[1] == 0.0 && a.com_m[2] == b.com_z_m &&
         a.inertia_kgm2[0] == b.inertia_kgm2[0] && a.inertia_kgm2[1] == b.inertia_kgm2[1] &&
         a.inertia_kgm2[2] == b.inertia_kgm2[2];
}
static_assert(same_segment(BodyConfig::nominal_segment(0), params::kTorso) &&
                  same_segment(BodyConfig::nominal_segment(1), params::kThigh) &&
                  same_segment(BodyConfig::nominal_segment(2), params::kShank) &&
                  BodyConfig::kNominalThighLength_m == params::kThighLength_m &&
                  BodyConfig::kNominalShankLength_m == params::kShankLength_m,
              "BodyConfig's nominal robot must be robot_params.h");

// The torso with its payload: a point mass at payload_p_T_m from the nominal torso CoM.
MassProperties torso_mass_properties(const BodyConfig& b) {
  const MassProperties t = segment_mass_properties(b.torso);
  if (!(b.payload_kg > 0)) return t;
  const SegmentConfig nominal = BodyConfig::nominal_segment(0);
  const Vec3 r(nominal.com_m[0] + b.payload_p_T_m[0], nominal.com_m[1] + b.payload_p_T_m[1],
               nominal.com_m[2] + b.payload_p_T_m[2]);
  const double m = t.getMass() + b.payload_kg;
  const Vec3 com = (t.getMass() * t.getMassCenter() + b.payload_kg * r) / m;
  return MassProperties(m, com, t.calcInertia() + Inertia::pointMassAt(r, b.payload_kg));
}

// A shank that gives foot_mass_kg to a foot at its end: its CoM moves so that shank +
// foot (legs straight) keep the shank's mass and CoM; its inertia scales with its mass.
SegmentConfig shank_without_foot(SegmentConfig s, double shank_length_m, double foot_mass_kg) {
  const double m = s.mass_kg - foot_mass_kg;
  for (int i = 0; i < 3; ++i) {
    const double ankle = i == 2 ? -shank_length_m : 0.0;
    s.com_m[i] = (s.mass_kg * s.com_m[i] - foot_mass_kg * ankle) / m;
    s.inertia_kgm2[i] *= m / s.mass_kg;
  }
  s.mass_kg = m;
  return s;
}

// Pin joints rotate about their frames' z; turn z into the segment's +y (pitch).
const Rotation kZToY(-Pi / 2, XAxis);

}  // namespace

Vec3 foot_station_in_shank() { return Vec3(0, 0, -params::kShankLength_m); }

Vec3 hip_location_in_torso(int side) {
  return Vec3(0, side == 0 ? params::kHipHalfWidth_m : -params::kHipHalfWidth_m, 0);
}

Vec3 RobotModel::torso_com_in_torso() { return Vec3(0, 0, params::kTorso.com_z_m); }

RobotModel::RobotModel() : RobotModel(BodyConfig{}, FeetConfig{}) {}

RobotModel::RobotModel(const BodyConfig& body, const FeetConfig& feet)
    : matter(system), forces(system), gravity(forces, matter, -ZAxis, stride::tables::kGravity_mps2) {
  rigid_feet = feet.model == FootModel::kRigid;
  for (int side = 0; side < 2; ++side)
    leg_length_m[side] = body.thigh_length_m[side] + body.shank_length_m[side];
  const MassProperties torso_mp = torso_mass_properties(body);
  torso_com_T = torso_mp.getMassCenter();
  torso = MobilizedBody::Free(matter.Ground(), Transform(), Body::Rigid(torso_mp), Transform());
  for (int side = 0; side < 2; ++side) {
    foot_station_S[side] = Vec3(0, 0, -body.shank_length_m[side]);
    const SegmentConfig shank_p =
        rigid_feet ? shank_without_foot(body.shank[side], body.shank_length_m[side], feet.foot_mass_kg)
                   : body.shank[side];
    thigh[side] = MobilizedBody::Gimbal(torso, Transform(hip_location_in_torso(side)),
                                        Body::Rigid(segment_mass_properties(body.thigh[side])), Transform());
    shank[side] =
        MobilizedBody::Pin(thigh[side], Transform(kZToY, Vec3(0, 0, -body.thigh_length_m[side])),
                           Body::Rigid(segment_mass_properties(shank_p)), Transform(kZToY, Vec3(0)));
  }
  if (rigid_feet) {
    const SegmentConfig foot_p{feet.foot_mass_kg, {0.0, 0.0, 0.0}, feet.foot_inertia_kgm2};
    const Rotation flip(Pi, ZAxis);
    for (int side = 0; side < 2; ++side)
      foot[side] =
          MobilizedBody::Universal(shank[side], Transform(flip, foot_station_S[side]),
                                   Body::Rigid(segment_mass_properties(foot_p)), Transform(flip, Vec3(0)));
  }
  system.realizeTopology();
}

State RobotModel::default_state() const {
  State s = system.getDefaultState();
  torso.setQToFitTranslation(s, Vec3(0, 0, leg_length_m[0]));
  system.realize(s, Stage::Position);
  return s;
}

Vec3 RobotModel::foot_position(const State& s, int side) const {
  return shank[side].findStationLocationInGround(s, foot_station_S[side]);
}

Vec3 RobotModel::foot_velocity(const State& s, int side) const {
  return shank[side].findStationVelocityInGround(s, foot_station_S[side]);
}

Vec3 RobotModel::com_position(const State& s) const { return matter.calcSystemMassCenterLocationInGround(s); }

Vec3 RobotModel::com_velocity(const State& s) const { return matter.calcSystemMassCenterVelocityInGround(s); }

}  // namespace stride::simhost
