#pragma once
/// @file
/// The plant: what the simulated robot is, as opposed to the controller's nominal model
/// (DESIGN.md section 9). A plant is a profile file in simhost/plants/ (`ideal`: the
/// model itself, bit for bit today's simulator; `realistic`: documented typical values),
/// optionally overridden field by field from a scenario's `plant` section or from
/// `--plant NAME|FILE`. Every random draw (noise, biases, per-segment errors, rough
/// ground) is seeded from the scenario seed, so a run is reproducible.
///
/// The defaults of every struct below are the `ideal` plant: exact sensors, ideal torque
/// sources, the nominal body, point feet, flat ground with mu = tables::kFriction and
/// the near-critically damped contact law. Field units are in their names; the JSON
/// keys are the member names (JSON format and each field's meaning: simhost/README.md).
///
/// Not RT code (strings, heap); the simulator is not on the robot.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "stride/tables/constants.h"

namespace stride::simhost {

// ---- sensors (emulated CAN nodes, simhost/src/nodes.cc) ----

/// Joint encoders: what a drive measures of its joint angle.
struct EncoderPlant {
  double resolution_rad = 0.0;  ///< quantisation step (0: exact)
  double noise_rad = 0.0;       ///< white noise sigma, before quantisation
};

/// Joint velocity as a drive reports it.
struct JointVelocityPlant {
  /// false: the true joint velocity (plus noise_radps); true: differentiated from the
  /// drive's own (quantised, noisy) encoder at drive_rate_hz, then low-pass filtered.
  bool differentiated = false;
  double drive_rate_hz = 2000.0;  ///< the drive's sampling rate (differentiated)
  double lowpass_hz = 0.0;        ///< first-order low-pass cut-off (0: none)
  double noise_radps = 0.0;       ///< extra white noise sigma on the reported velocity
};

/// Gyro (IMU angular rate, torso frame).
struct GyroPlant {
  double noise_density_dps_rthz = 0.0;  ///< white noise density [deg/s/sqrt(Hz)]
  double bias_dps = 0.0;                ///< constant bias magnitude per axis, seeded sign
  double bias_instability_dph = 0.0;    ///< bias random walk [deg/h] (per sqrt(h))
};

/// Accelerometer (specific force at the IMU, torso frame).
struct AccelPlant {
  double noise_density_ug_rthz = 0.0;  ///< white noise density [micro-g/sqrt(Hz)]
  double bias_mg = 0.0;                ///< constant bias magnitude per axis [milli-g], seeded sign
};

/// Orientation as the IMU's onboard AHRS reports it.
struct AhrsPlant {
  double tilt_bias_deg = 0.0;          ///< constant tilt error, seeded direction
  double tilt_noise_deg = 0.0;         ///< white tilt noise sigma per axis
  double yaw_drift_deg_per_min = 0.0;  ///< yaw error growing linearly with time
};

/// Foot force/torque sensors.
struct FootFtPlant {
  double force_noise_N = 0.0;       ///< white noise sigma per axis
  double force_offset_max_N = 0.0;  ///< constant offset per axis, uniform in +/- this (seeded)
  double moment_noise_Nm = 0.0;     ///< white noise sigma per axis
  double scale_error_max = 0.0;     ///< gain error, uniform in 1 +/- this (seeded)
};

struct SensorPlant {
  EncoderPlant encoder{};
  JointVelocityPlant joint_velocity{};
  GyroPlant gyro{};
  AccelPlant accel{};
  AhrsPlant ahrs{};
  FootFtPlant foot_ft{};
  /// Whole control periods between the instant a TPDO samples and the world instant
  /// it reports (0: the SYNC instant, as today).
  int latency_periods = 0;
};

// ---- actuators (drive emulation: servo, noise; world: friction, hard stops) ----

struct ActuatorPlant {
  /// Torque servo of a hydraulic joint: 0 = ideal (the latched torque acts at once),
  /// 1 = first order at bandwidth_hz, 2 = second order at bandwidth_hz with `damping`.
  int servo_order = 0;
  double bandwidth_hz = 0.0;
  double damping = 0.7;              ///< second-order damping ratio
  double torque_noise_Nm = 0.0;      ///< white noise sigma on the applied torque
  int transport_delay_periods = 0;   ///< whole periods between latch and servo input
  double coulomb_Nm = 0.0;           ///< joint Coulomb friction (leg joints)
  double viscous_Nms_per_rad = 0.0;  ///< joint viscous friction (leg joints)
  /// Hard stops at the robot's mechanical joint limits, one-sided spring-dampers.
  bool hard_stops = false;
  double hard_stop_stiffness_Nm_per_rad = 2.0e4;
  double hard_stop_damping_Nms_per_rad = 200.0;
};

// ---- body (world: the Simbody robot differs from core/model's nominal one) ----

struct BodyPlant {
  double mass_error_max_frac = 0.0;                    ///< per segment, uniform in +/- (seeded)
  double com_error_max_m = 0.0;                        ///< per segment and axis, uniform in +/- (seeded)
  double inertia_error_max_frac = 0.0;                 ///< per segment, uniform in +/- (seeded)
  double payload_kg = 0.0;                             ///< extra point mass on the torso
  std::array<double, 3> payload_p_T_m{0.0, 0.0, 0.0};  ///< its place, torso frame (from the torso CoM)
  double leg_length_error_max_m = 0.0;                 ///< thigh and shank length, uniform in +/- (seeded)
};

// ---- feet and ground (world) ----

struct FeetPlant {
  /// "point": today's point foot (ground moment clamped to the CoP limits);
  /// "rigid": a foot body on the ankle roll/pitch joints with a sole touching at its corners.
  std::string model = "point";
  double sole_length_m = 2.0 * stride::tables::kFootHalfLength_m;  ///< 0.20 m
  double sole_width_m = 2.0 * stride::tables::kFootHalfWidth_m;    ///< 0.10 m
  double foot_mass_kg = 2.0;  ///< rigid only: the foot body (taken from the shank)
};

/// A box on the ground the robot is not told of (a step, a kerb).
struct GroundBox {
  std::array<double, 2> center_xy_m{0.0, 0.0};
  std::array<double, 2> size_xy_m{0.0, 0.0};
  double height_m = 0.0;
};

struct GroundPlant {
  double mu = stride::tables::kFriction;
  /// Contact law: "damped" (today's: near-critically damped normal spring-damper, no
  /// bounce) or "bouncy" (a hard sole on a hard floor: restitution, little damping).
  std::string contact_law = "damped";
  double stiffness_Npm = 1.5e5;  ///< normal stiffness per contact point group (foot)
  double damping_Nspm = 2.0e3;   ///< normal damping (damped law)
  double restitution = 0.0;      ///< bouncy law: coefficient of restitution
  double slope_pitch_deg = 0.0;  ///< ground plane pitch (+: uphill in +x)
  double slope_roll_deg = 0.0;   ///< ground plane roll (+: uphill in -y)
  std::vector<GroundBox> boxes;
  double rough_amplitude_m = 0.0;  ///< seeded height field, uniform in +/- this
  double rough_cell_m = 0.10;      ///< its cell size (bilinear between cell corners)
  double rough_x_min_m = -1.0e9;   ///< the patch spans rough_x_min_m <= x <= rough_x_max_m
  double rough_x_max_m = 1.0e9;
};

// ---- CAN bus physical layer (simhost/src/fault_bus.cc) ----

struct CanPlant {
  /// Each frame whose bits were flipped fails the CRC: an error frame and a
  /// retransmission (a delay of retransmit_s each), lost only after retry_limit tries.
  int retry_limit = 16;
  double retransmit_s = 150e-6;  ///< one error frame + one retransmission at 1 Mbit/s
  /// Rate of corrupted frames that pass the CRC and reach the receiver (per frame).
  double undetected_rate = 0.0;
};

struct Plant {
  std::string name = "ideal";
  SensorPlant sensors{};
  ActuatorPlant actuators{};
  BodyPlant body{};
  FeetPlant feet{};
  GroundPlant ground{};
  CanPlant can{};
};

/// Loads `name_or_file`: a file path (containing '/' or ending in .json), or the name of
/// a profile in the plants directory (simhost/plants/NAME.json; $STRIDE_PLANTS_DIR
/// overrides). A profile may name a base profile ("profile": "realistic") and override
/// fields. On error returns false and sets *error to "<file>:<line>: <pointer>: <what>".
bool load_plant(const std::string& name_or_file, Plant& out, std::string* error);

/// Every field of `p` as JSON text (object), for summaries: a result says what it ran on.
std::string plant_to_json(const Plant& p);

}  // namespace stride::simhost
