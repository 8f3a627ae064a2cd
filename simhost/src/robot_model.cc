#include "stride/simhost/robot_model.h"

#include "stride/core/model/robot_params.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

namespace params = stride::core::model;
using namespace SimTK;

namespace {

// A segment body: mass, CoM on the segment z axis, central principal inertia shifted
// to the body origin (MassProperties takes the inertia about the body origin).
Body::Rigid segmentBody(const params::SegmentParams& p) {
  const Vec3 com(0, 0, p.com_z_m);
  const Inertia central(Vec3(p.inertia_kgm2[0], p.inertia_kgm2[1], p.inertia_kgm2[2]));
  return Body::Rigid(MassProperties(p.mass_kg, com, central.shiftFromMassCenter(com, p.mass_kg)));
}

// Pin joints rotate about their frames' z; turn z into the segment's +y (pitch).
const Rotation kZToY(-Pi / 2, XAxis);

}  // namespace

Vec3 footStationInShank() { return Vec3(0, 0, -params::kShankLength_m); }

Vec3 hipLocationInTorso(int side) {
  return Vec3(0, side == 0 ? params::kHipHalfWidth_m : -params::kHipHalfWidth_m, 0);
}

Vec3 RobotModel::torsoComInTorso() { return Vec3(0, 0, params::kTorso.com_z_m); }

RobotModel::RobotModel()
    : matter(system),
      forces(system),
      gravity(forces, matter, -ZAxis, stride::tables::kGravity_mps2) {
  torso = MobilizedBody::Free(matter.Ground(), Transform(), segmentBody(params::kTorso), Transform());
  for (int side = 0; side < 2; ++side) {
    thigh[side] = MobilizedBody::Gimbal(torso, Transform(hipLocationInTorso(side)),
                                        segmentBody(params::kThigh), Transform());
    shank[side] = MobilizedBody::Pin(thigh[side], Transform(kZToY, Vec3(0, 0, -params::kThighLength_m)),
                                     segmentBody(params::kShank), Transform(kZToY, Vec3(0)));
  }
  system.realizeTopology();
}

State RobotModel::defaultState() const {
  State s = system.getDefaultState();
  torso.setQToFitTranslation(s, Vec3(0, 0, params::kThighLength_m + params::kShankLength_m));
  system.realize(s, Stage::Position);
  return s;
}

Vec3 RobotModel::footPosition(const State& s, int side) const {
  return shank[side].findStationLocationInGround(s, footStationInShank());
}

Vec3 RobotModel::footVelocity(const State& s, int side) const {
  return shank[side].findStationVelocityInGround(s, footStationInShank());
}

Vec3 RobotModel::comPosition(const State& s) const { return matter.calcSystemMassCenterLocationInGround(s); }

Vec3 RobotModel::comVelocity(const State& s) const {
  return matter.calcSystemMassCenterVelocityInGround(s);
}

}  // namespace stride::simhost
