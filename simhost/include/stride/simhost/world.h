#pragma once
/// @file
/// The simulated robot on its ground: the Simbody model of robot_model.h plus the
/// point-foot contact, the 12 actuator inputs and external pushes, stepped at a
/// fixed step that divides the 2.5 ms control period (DESIGN.md section 6).
///
/// This header does not include Simbody (pimpl), so code that mixes it with C++20
/// headers (drivers/, firmware/) needs neither Simbody nor NDEBUG tricks.
///
/// Frames and units: Ground (world) z up, x forward, y left; SI units in names.
/// q / u follow robot_model.h and core/model/robot_indices.h exactly.
/// Actuator order (core/model/robot_indices.h): 0..2 left hip x,y,z, 3 left knee,
/// 4..6 right hip, 7 right knee, 8 left foot roll (tau_x about Ground x), 9 left foot
/// pitch (tau_y about Ground y), 10/11 right foot roll/pitch. Joint torques are the
/// generalised forces of the Gimbal / Pin coordinates (torque about each serial
/// joint axis, on the child, reacted on the parent). Foot torques are the moment the
/// ground applies to the shank at the foot point, only while the foot is in contact,
/// clamped to |tau_x| <= w_f fz and |tau_y| <= l_f fz (a positive tau_y accelerates
/// the CoM forward, +x; a positive tau_x accelerates it toward -y).
///
/// With WorldConfig::feet.model == kRigid, the foot torques 8..11 are instead the ankle
/// drives' joint torques between shank and a foot body (a Universal ankle, roll then
/// pitch, in the drive's sense) whose sole touches the ground at its four corners, each
/// a contact point as below without the yaw spring; nothing clamps them (the CoP
/// limit is the sole's edge). Other WorldConfig parts shape the ground (slope, boxes,
/// a rough patch), change the contact law (bouncy), the body (segment errors, payload,
/// leg lengths) and add joint friction and hard stops (simhost/README.md).
///
/// Contact (per point foot, in Ground; on shaped ground along the local normal):
/// - normal: fz = max(0, k_n d - b_n vz) with penetration d = -z_foot > 0;
/// - tangential: a spring-damper to a rest point p0 set at touchdown,
///   f_t = -k_t (p_xy - p0) - b_t v_xy; if |f_t| > mu fz the foot slips: f_t is
///   scaled onto the cone and p0 is moved so that the spring-damper gives exactly
///   that force (rest-point reset);
/// - yaw: a torsional spring-damper to a rest heading psi0 set at touchdown, limited
///   to |tau_z| <= mu_r fz with the same reset on slip.
/// The contact forces are computed at the start of each step from the state there
/// and held over the step (explicit, as SemiExplicitEuler evaluates them anyway).
///
/// Determinism: single-threaded, no clocks, no randomness (the rough ground's heights
/// are a fixed function of GroundConfig::rough_seed): the same configuration and
/// sequence of calls give bitwise-identical states.
/// Not real-time safe (Simbody allocates); the simulator is not on the robot.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "stride/tables/constants.h"

namespace stride::simhost {

/// Contact law of the ground (ContactParams::law).
enum class ContactLaw : int {
  /// fz = max(0, k_n d - b_n vz): near-critically damped, never bounces (the default).
  kDamped = 0,
  /// A hard sole on a hard floor, Hunt-Crossley style: fz = max(0, k_n d + c d (-vz))
  /// with c = alpha(e) k_n / v_in, v_in the approach speed at touchdown (per contact
  /// point, at least 0.1 m/s). alpha(e) is solved at construction so that the impact of
  /// a mass on this law rebounds with restitution e exactly, whatever the mass and
  /// speed (the law's restitution depends on c v_in / k_n alone).
  kBouncy = 1,
};

/// Contact model parameters. Defaults give a 2.6 mm static deflection per foot
/// standing, a near-critically damped normal response and stay stable at h = 0.5 ms.
/// A rigid foot splits k_normal, b_normal, k_tangent and b_tangent equally among
/// its four sole corners (so the foot as a whole has the same stiffness).
struct ContactParams {
  double k_normal_Npm = 1.5e5;                                    ///< normal stiffness (per foot)
  double b_normal_Nspm = 2.0e3;                                   ///< normal damping (per foot, damped law)
  double k_tangent_Npm = 1.0e5;                                   ///< friction spring
  double b_tangent_Nspm = 1.0e3;                                  ///< friction damper
  double mu = stride::tables::kFriction;                          ///< Coulomb friction coefficient
  double k_yaw_Nmprad = 300.0;                                    ///< torsional friction spring (point feet)
  double b_yaw_Nmsprad = 5.0;                                     ///< torsional friction damper (point feet)
  double mu_yaw_m = stride::tables::kYawFriction_m;               ///< |tau_z| <= mu_yaw fz (point feet)
  double foot_half_width_m = stride::tables::kFootHalfWidth_m;    ///< w_f: |tau_x| <= w_f fz (point feet)
  double foot_half_length_m = stride::tables::kFootHalfLength_m;  ///< l_f: |tau_y| <= l_f fz (point feet)
  ContactLaw law = ContactLaw::kDamped;
  double restitution = 0.0;  ///< e of the bouncy law, in [0, 1)
};

/// A raised box on the ground (a step, a kerb): footprint centre and size in Ground
/// x/y, height above the base ground at its centre. Its top is flat (normal +z).
struct GroundBoxConfig {
  std::array<double, 2> center_xy_m{0.0, 0.0};
  std::array<double, 2> size_xy_m{0.0, 0.0};
  double height_m = 0.0;
};

/// The ground's shape: a plane (slope), plus a seeded rough patch, plus boxes.
/// Default: the flat floor z = 0.
struct GroundConfig {
  double slope_pitch_rad = 0.0;  ///< plane z = x tan(pitch) - y tan(roll): +pitch uphill in +x
  double slope_roll_rad = 0.0;   ///< +roll uphill in -y
  std::vector<GroundBoxConfig> boxes;
  /// Rough patch: heights uniform in +/- rough_amplitude_m at the corners of a square
  /// grid of rough_cell_m (drawn from rough_seed, one value per corner), bilinear in
  /// between, added to the plane for rough_x_min_m <= x <= rough_x_max_m (corners
  /// outside are 0, so the patch ramps in over one cell).
  double rough_amplitude_m = 0.0;
  double rough_cell_m = 0.10;
  double rough_x_min_m = -1.0e9;
  double rough_x_max_m = 1.0e9;
  std::uint64_t rough_seed = 0;
};

/// One rigid segment as the simulated robot has it (segment frame of robot_model.h).
struct SegmentConfig {
  double mass_kg = 0.0;
  std::array<double, 3> com_m{};         ///< CoM in the segment frame
  std::array<double, 3> inertia_kgm2{};  ///< central principal moments, segment axes
};

/// The simulated robot's body. Defaults: core/model's nominal robot_params.h.
struct BodyConfig {
  SegmentConfig torso = nominal_segment(0);
  std::array<SegmentConfig, 2> thigh{nominal_segment(1), nominal_segment(1)};  ///< [0] left
  std::array<SegmentConfig, 2> shank{nominal_segment(2), nominal_segment(2)};
  std::array<double, 2> thigh_length_m{kNominalThighLength_m, kNominalThighLength_m};
  std::array<double, 2> shank_length_m{kNominalShankLength_m, kNominalShankLength_m};
  double payload_kg = 0.0;  ///< point mass fixed to the torso
  /// Its place in the torso frame, from the nominal torso CoM (0, 0, 0.38).
  std::array<double, 3> payload_p_T_m{0.0, 0.0, 0.0};

  static constexpr double kNominalThighLength_m = 0.45;
  static constexpr double kNominalShankLength_m = 0.45;
  /// 0 torso, 1 thigh, 2 shank (values of robot_params.h; world.cc checks them).
  static constexpr SegmentConfig nominal_segment(int which) {
    return which == 0   ? SegmentConfig{50.0, {0.0, 0.0, 0.38}, {2.04, 1.875, 0.915}}
           : which == 1 ? SegmentConfig{8.0, {0.0, 0.0, -0.225}, {0.14, 0.14, 0.02}}
                        : SegmentConfig{6.0, {0.0, 0.0, -0.225}, {0.10, 0.10, 0.012}};
  }
};

enum class FootModel : int {
  kPoint = 0,  ///< a point at the shank's end; foot torques are a clamped ground moment
  kRigid = 1,  ///< a foot body on an ankle roll-pitch joint, sole touching at 4 corners
};

/// Feet. The rigid foot: a body on a Universal (roll, then pitch) ankle at the shank's
/// end; its sole is a sole_length x sole_width rectangle in the plane through the ankle
/// (the controller's foot point is the ankle, on the sole, as its model assumes);
/// its mass is taken from the shank, whose CoM moves so that shank + foot keep the
/// shank's nominal mass and CoM (legs straight); its CoM is at the ankle.
struct FeetConfig {
  FootModel model = FootModel::kPoint;
  double sole_length_m = 2.0 * stride::tables::kFootHalfLength_m;  ///< along the foot x
  double sole_width_m = 2.0 * stride::tables::kFootHalfWidth_m;    ///< along the foot y
  double foot_mass_kg = 2.0;
  /// Central principal inertia (foot x, y, z); default: a uniform 0.20 x 0.10 x 0.08 m
  /// box of 2 kg (foot plate, F/T sensor and ankle housing).
  std::array<double, 3> foot_inertia_kgm2{2.0 * (0.01 + 0.0064) / 12.0, 2.0 * (0.04 + 0.0064) / 12.0,
                                          2.0 * (0.04 + 0.01) / 12.0};
};

/// Passive joint torques on the 8 leg joints, computed from the state at the start of
/// each step and held over it (like the contact).
struct JointPassiveConfig {
  double coulomb_Nm = 0.0;                ///< tau = -coulomb tanh(qd / coulomb_smoothing_radps)
  double coulomb_smoothing_radps = 0.05;  ///< velocity scale of the smoothed Coulomb law
  double viscous_Nms_per_rad = 0.0;       ///< tau = -viscous qd
  /// Hard stops at kJointStopMin/Max_rad: tau = -(k pen + b pen_rate), never pulling.
  bool hard_stops = false;
  double hard_stop_stiffness_Nm_per_rad = 2.0e4;
  double hard_stop_damping_Nms_per_rad = 200.0;
};

/// Mechanical range of the 8 leg joints (actuator order 0..7: hip x, y, z, knee, left
/// then right), the joint limits of the firmware configuration
/// (firmware/config/stride-firmware.json, offset 0, sign +1).
inline constexpr std::array<double, 8> kJointStopMin_rad{-0.6, -1.6, -0.8, -0.1, -0.6, -1.6, -0.8, -0.1};
inline constexpr std::array<double, 8> kJointStopMax_rad{0.6, 1.0, 0.8, 2.4, 0.6, 1.0, 0.8, 2.4};

/// Mechanical range of a rigid foot's ankle [rad], roll and pitch (drive sense), the
/// same for both feet: one-sided spring-dampers (hard_stop_stiffness/damping of
/// JointPassiveConfig) always act there, so a free foot cannot turn over.
inline constexpr double kAnkleRollStop_rad = 0.5;
inline constexpr double kAnklePitchStop_rad = 0.8;

/// World construction parameters. The default is the nominal robot on the flat floor
/// with point feet (and gives the same trajectories, bit for bit, as before these
/// options existed).
struct WorldConfig {
  /// Fixed integration step [s]; must divide the control period (2.5 ms) exactly.
  double step_s = 0.5e-3;
  ContactParams contact{};
  /// IMU location in the torso frame [m] (axes aligned with the torso frame).
  std::array<double, 3> p_T_imu_m{0.0, 0.0, 0.20};
  BodyConfig body{};
  FeetConfig feet{};
  GroundConfig ground{};
  JointPassiveConfig joints{};
  /// reset(): move the torso vertically so that the lower foot sits at the standing
  /// static deflection in the ground below it (a robot whose legs, feet or ground are
  /// not the nominal ones is put down on its feet, not into the floor).
  bool fit_feet_on_reset = false;
};

inline constexpr int kNumActuators = 12;
inline constexpr int kNumJointDrives = 8;

/// The ground truth of one foot.
struct FootTruth {
  std::array<double, 3> p_W_m{};       ///< foot point position
  std::array<double, 3> v_W_mps{};     ///< foot point velocity
  std::array<double, 3> f_W_N{};       ///< force of the ground on the foot
  std::array<double, 3> tau_W_Nm{};    ///< moment of the ground on the foot (x, y: actuated, z: yaw friction)
  std::array<double, 2> p0_W_m{};      ///< friction rest point (valid in contact)
  bool in_contact = false;             ///< penetrating the ground (d > 0)
  bool slipping = false;               ///< friction cone or yaw limit reached this step
  std::array<double, 3> cop_W_m{};     ///< centre of pressure on the ground (valid in contact)
  std::array<double, 3> n_W{0, 0, 1};  ///< ground normal at the foot (mean over touching corners)
  int corners_in_contact = 0;          ///< rigid foot: sole corners touching (point foot: 0/1)
  std::array<double, 3> sole_z_W{0, 0, 1};  ///< rigid foot: the sole's normal (foot z axis) in Ground
};

/// Everything the simulator knows at one instant (sampled at control-period boundaries).
struct GroundTruth {
  double t_s = 0.0;
  std::array<double, 15> q{};
  std::array<double, 14> u{};
  std::array<double, 3> p_W_com_m{};  ///< whole-robot CoM
  std::array<double, 3> v_W_com_mps{};
  std::array<double, 3> p_W_torso_com_m{};      ///< torso CoM (fall criterion, push point)
  std::array<double, 4> quat_WT{1, 0, 0, 0};    ///< torso orientation w, x, y, z
  std::array<double, 3> omega_T_radps{};        ///< torso angular velocity, torso frame (gyro)
  std::array<double, 3> f_T_imu_mps2{};         ///< specific force at the IMU, torso frame (accelerometer)
  double tilt_rad = 0.0;                        ///< angle between torso z and world z
  std::array<FootTruth, 2> foot{};              ///< [0] left, [1] right
  std::array<double, kNumActuators> tau_cmd{};  ///< inputs as given
  std::array<double, kNumActuators> tau_applied{};  ///< after the contact clamps (joints: as given)
  std::array<double, 3> f_W_push_N{};               ///< push force on the torso CoM
  /// Rigid feet: ankle [side][0 roll, 1 pitch] angle and rate, in the drive's sense (a
  /// positive foot torque tau_cmd[8..11] accelerates it positively); 0 with point feet.
  std::array<std::array<double, 2>, 2> ankle_q_rad{};
  std::array<std::array<double, 2>, 2> ankle_u_radps{};
  /// Friction + hard-stop torque on each leg joint (actuator order 0..7), acting with tau_applied.
  std::array<double, kNumJointDrives> tau_passive_Nm{};
  std::int64_t steps = 0;  ///< integration steps since reset
  bool diverged = false;   ///< integration failed (state frozen since); a fall
  /// Stick-figure points in Ground [m], for pictures: kPoint* order.
  std::array<std::array<double, 3>, 7> points_W_m{};
};

/// Order of GroundTruth::points_W_m.
enum StickPoint : int {
  kPointTorsoTop = 0,  ///< (0, 0, 0.6) of the torso frame (top of the torso box)
  kPointLeftHip,
  kPointLeftKnee,
  kPointLeftFoot,
  kPointRightHip,
  kPointRightKnee,
  kPointRightFoot,
};

/// The simulated robot and ground. See the file comment.
class World {
 public:
  /// Builds the model; aborts with a message if step_s does not divide 2.5 ms.
  explicit World(const WorldConfig& config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Resets to the given q (quaternion normalised) and u, time 0, contact memory
  /// cleared, inputs zero.
  void reset(const std::array<double, 15>& q, const std::array<double, 14>& u);
  /// Resets to a symmetric standing pose: knees bent by knee_rad (hips pitched by
  /// -knee_rad/2 so the feet stay under the hips), feet just in static contact,
  /// torso upright at yaw 0, at rest, feet at (x_m, +/-0.10).
  void reset_standing(double knee_rad = 0.3, double x_m = 0.0, double y_m = 0.0);
  /// q of the standing pose used by reset_standing (no Simbody needed).
  [[nodiscard]] static std::array<double, 15> standing_q(double knee_rad, double x_m = 0.0, double y_m = 0.0);

  /// Sets the 12 actuator inputs (held until changed). Non-finite values become 0.
  void set_actuator_torques(const std::array<double, kNumActuators>& tau);
  /// Sets the external force on the torso CoM, Ground frame [N] (held until changed).
  void set_push_force(const std::array<double, 3>& f_W_N);

  /// Advances by n_steps integration steps.
  void step(std::int64_t n_steps);
  /// Advances by dt_s, which must be a whole number of steps (rounded to nearest).
  void advance(double dt_s);

  /// Ground truth at the current time (recomputed lazily after each advance).
  [[nodiscard]] const GroundTruth& truth();
  /// The generalised coordinates and speeds now (robot_indices.h order; rigid feet's
  /// ankles not included), without the force and acceleration stages truth() computes:
  /// for the drives' own fast sampling loop.
  void generalized_state(std::array<double, 15>* q, std::array<double, 14>* u) const;
  /// Integration steps since reset.
  [[nodiscard]] std::int64_t steps() const;
  [[nodiscard]] double time_s() const;
  /// Height of the ground surface at (x, y) in Ground [m]: plane + rough patch, or the
  /// top of a box there.
  [[nodiscard]] double ground_height_m(double x_m, double y_m) const;
  [[nodiscard]] double step_s() const;
  [[nodiscard]] const WorldConfig& config() const;

  /// The Simbody side, for tests and the renderer (robot_model.h, needs Simbody).
  struct Impl;
  [[nodiscard]] Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace stride::simhost
