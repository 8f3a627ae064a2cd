#pragma once
// Private: the Simbody side of World (world.h). Includes Simbody.
#include <array>

#include "stride/simhost/robot_model.h"
#include "stride/simhost/world.h"

namespace stride::simhost {

/// Friction memory of one foot: rest point and rest heading, set at touchdown.
struct ContactMemory {
  bool anchored = false;
  SimTK::Vec2 p0{0, 0};
  double psi0 = 0.0;
};

struct World::Impl {
  explicit Impl(const WorldConfig& c);

  /// Computes contact + push body forces from s (realized to Velocity here) and stores
  /// them in s's DiscreteForces. commit: keep the updated friction memory (only when
  /// the step is then taken, so sampling truth() never changes the trajectory).
  void computeContact(SimTK::State& s, bool commit);
  void applyJointTorques(SimTK::State& s);
  void initialize(const SimTK::State& s);
  void stepOnce();
  void fillTruth();

  WorldConfig config;
  RobotModel model;
  SimTK::Force::DiscreteForces discrete;
  SimTK::SemiExplicitEulerIntegrator integ;
  std::array<ContactMemory, 2> memory{};
  std::array<FootTruth, 2> foot{};
  std::array<double, kNumActuators> tau_cmd{};
  std::array<double, kNumActuators> tau_applied{};
  std::array<double, 3> push{};
  std::int64_t steps = 0;
  GroundTruth truth{};
  bool truth_valid = false;
  bool diverged = false;       ///< integration failed; state frozen
  SimTK::State last_good;
  SimTK::Vector_<SimTK::SpatialVec> body_forces_buf;
  SimTK::Vector mobility_buf;
};

}  // namespace stride::simhost
