#pragma once
// Private: the Simbody side of World (world.h). Includes Simbody.
#include <array>

#include "stride/simhost/robot_model.h"
#include "stride/simhost/world.h"

namespace stride::simhost {

/// Friction memory of one point foot: rest point and rest heading, set at touchdown.
struct ContactMemory {
  bool anchored = false;
  SimTK::Vec2 p0{0, 0};
  double psi0 = 0.0;
};

/// Memory of one contact point on a shaped ground (or of a rigid foot's sole corner):
/// the friction rest point (Ground, 3D) and the approach speed at touchdown.
struct PointMemory {
  bool anchored = false;
  SimTK::Vec3 p0{0, 0, 0};
  double v_in_mps = 0.0;
};

/// Contact of a point with the ground: penetration along the local normal.
struct GroundContact {
  double depth_m = 0.0;    ///< > 0: penetrating
  SimTK::Vec3 n{0, 0, 1};  ///< unit normal of the surface there (out of the ground)
};

/// The ground's shape (GroundConfig): plane + rough patch + boxes.
class GroundShape {
 public:
  explicit GroundShape(const GroundConfig& c);
  /// Height of the base ground (plane + rough, no boxes) and its gradient.
  [[nodiscard]] double base_height(double x, double y, double* dhdx, double* dhdy) const;
  /// Penetration and normal at p. Outside every box: the base ground, depth along its
  /// normal (exact on the plane, first order on the rough patch). Inside a box's volume:
  /// the nearest of its top and four side faces (flat faces, their own normals).
  [[nodiscard]] GroundContact query(const SimTK::Vec3& p) const;
  /// The surface's height at (x, y): a box's top where there is one, else the base ground.
  [[nodiscard]] double surface_height(double x, double y) const;

 private:
  double rough_corner(long i, long j) const;
  GroundConfig c_;
  double tan_pitch_ = 0.0, tan_roll_ = 0.0;
};

struct World::Impl {
  explicit Impl(const WorldConfig& c);

  /// Computes contact + push body forces from s (realized to Velocity here) and stores
  /// them in s's DiscreteForces. commit: keep the updated friction memory (only when
  /// the step is then taken, so sampling truth() never changes the trajectory).
  void compute_contact(SimTK::State& s, bool commit);
  void apply_joint_torques(SimTK::State& s);
  void initialize(const SimTK::State& s);
  void step_once();
  // One semi-explicit Euler step of `state` to t1: the arithmetic, realizations and
  // projections of Simbody's SemiExplicitEulerIntegrator step, without its second
  // Position realization at the old q and its copies of the previous state. Nothing in
  // the model depends on time (gravity and discrete forces; no motion, no event), so the
  // State's time stays at the reset's and clock_s is the integration's clock: the Time
  // stage then stays realized across steps. Throws what a realization throws.
  void semi_explicit_euler_step(double t1);
  // Restarts the integration from the last saved (t, q, u) (after a failed step).
  void restore_last_good();
  void fill_truth();

  // Contact of one point (a point foot, a sole corner): the force of
  // the ground on it, in Ground. share: its fraction of the foot's stiffness/damping.
  SimTK::Vec3 point_contact(const SimTK::Vec3& p, const SimTK::Vec3& v, double share, PointMemory& mem,
                            bool& in_contact, bool& slipping, SimTK::Vec3& n, double& fn) const;
  void point_foot_contact(SimTK::State& s, int side, bool commit, SimTK::Vector_<SimTK::SpatialVec>& F);
  void rigid_foot_contact(SimTK::State& s, int side, bool commit, SimTK::Vector_<SimTK::SpatialVec>& F);
  // Passive torque (friction, hard stop) of leg joint a from the state.
  double passive_torque(const SimTK::State& s, int a) const;
  // Hard-stop torque of ankle coordinate i (side * 2 + 0 roll / 1 pitch), rigid feet.
  double ankle_stop_torque(const SimTK::State& s, int i) const;
  // Ankle angles that put the foot flat on the ground below it, heading with the shank.
  void level_feet(SimTK::State& s) const;
  // Deepest penetration of either foot (point or sole corners) [m]; realized to Position.
  double max_foot_depth(const SimTK::State& s) const;

  WorldConfig config;
  RobotModel model;
  GroundShape ground;
  SimTK::Force::DiscreteForces discrete;
  SimTK::SemiExplicitEulerIntegrator integ;  ///< initialize() only: realizes and projects a new state
  SimTK::State state;                        ///< the integrated state (forces in its DiscreteForces)
  double clock_s = 0.0;                      ///< time of `state` (its own time stays the reset's)
  SimTK::ProjectOptions project_options;     ///< the integrator's local projection options
  bool passive_on = false;
  double hc_alpha = 0.0;  ///< bouncy law: c = hc_alpha k / v_in
  std::array<ContactMemory, 2> memory{};
  std::array<PointMemory, 2> point_memory{};                         ///< point feet on shaped ground
  std::array<std::array<PointMemory, 4>, 2> corner_memory{};         ///< rigid feet
  std::array<std::array<SimTK::Vec3, 4>, 2> corners_F{};             ///< sole corners, foot frame
  std::array<int, 2> ankle_u{};                                      ///< first u of each ankle
  std::array<double, kNumJointDrives> damping_cap{};                 ///< explicit-step stability limit
  std::array<double, 4> ankle_damping_cap{}, ankle_stiffness_cap{};  ///< [side * 2 + roll/pitch]
  std::array<FootTruth, 2> foot{};
  std::array<double, kNumActuators> tau_cmd{};
  std::array<double, kNumActuators> tau_applied{};
  std::array<double, kNumJointDrives> tau_passive{};
  std::array<double, 3> push{};
  std::int64_t steps = 0;
  GroundTruth truth{};
  bool truth_valid = false;
  bool diverged = false;     ///< integration failed; state frozen
  double last_good_t = 0.0;  ///< restart point: time, q, u
  SimTK::Vector last_good_q, last_good_u;
  SimTK::Vector_<SimTK::SpatialVec> body_forces_buf;
  SimTK::Vector mobility_buf;
  SimTK::Vector q0_buf, qdot_buf, no_err_est;
};

}  // namespace stride::simhost
