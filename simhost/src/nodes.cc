#include "stride/simhost/nodes.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "stride/core/model/robot_indices.h"
#include "stride/core/model/robot_params.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

using namespace stride::drivers;
using namespace stride::drivers::proto;
namespace cm = stride::core::model;

static_assert(proto::kNumJoints == cm::kNumActuators, "one drive per actuator");

namespace {

// Saturates a physical value to what its int16 field can carry (the sensor clips).
double sat(double v, double scale, bool& saturated) {
  const double lim = 32767.0 * scale;
  if (!std::isfinite(v)) {
    saturated = true;
    return 0.0;
  }
  if (v > lim || v < -lim) {
    saturated = true;
    return v > 0 ? lim : -lim;
  }
  return v;
}

// ---- the plant: random streams, measured values, drive servo ----

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// xoshiro256** seeded by splitmix64: one independent stream per node and quantity.
class Rng {
 public:
  Rng() = default;
  Rng(std::uint64_t seed, std::uint8_t node, int quantity) {
    std::uint64_t x =
        seed ^ (0xA0761D6478BD642Full * (std::uint64_t(node) * 64u + std::uint64_t(quantity) + 1u));
    for (auto& w : s_) w = splitmix64(x);
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double symmetric(double a) { return a * (2.0 * uniform() - 1.0); }              // uniform in [-a, a)
  double gauss() {  // Box-Muller, one draw per call (no cached second value: streams stay simple)
    const double u1 = (double(next() >> 11) + 1.0) * (1.0 / 9007199254740992.0);  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  double sign() { return (next() >> 63) != 0 ? 1.0 : -1.0; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{1, 2, 3, 4};
};

// Quantities (the stream index within a node).
enum Quantity : int {
  kQEncoder = 0,
  kQVelocity,
  kQTorque,
  kQGyroNoise,
  kQGyroBias,
  kQGyroWalk,
  kQAccelNoise,
  kQAccelBias,
  kQTiltBias,
  kQTiltNoise,
  kQForceNoise,
  kQForceOffset,
  kQMomentNoise,
  kQScale,
};

using Quat = std::array<double, 4>;  // w, x, y, z
Quat qmul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
Quat from_rotvec(double x, double y, double z) {
  const double a = std::sqrt(x * x + y * y + z * z);
  if (a < 1e-300) return {1.0, 0.0, 0.0, 0.0};
  const double s = std::sin(0.5 * a) / a;
  return {std::cos(0.5 * a), x * s, y * s, z * s};
}

constexpr double kDeg = M_PI / 180.0;
constexpr double kG_mps2 = 9.80665;

}  // namespace

/// What the nodes report for one SYNC (before the int16 clip).
struct NodeEmulator::Measured {
  std::array<double, kNumJoints> q{}, qd{}, tau{};
  std::array<double, 3> gyro{}, accel{};
  std::array<double, 4> quat{1, 0, 0, 0};
  std::array<std::array<double, 3>, 2> force{}, moment{};
};

/// The plant's state: streams, constant errors, filters, servo states, delay lines.
struct NodeEmulator::PlantState {
  SensorPlant sp;
  ActuatorPlant ap;
  // Streams.
  std::array<Rng, kNumJoints> enc_rng, vel_rng, tau_rng;
  Rng gyro_rng, walk_rng, accel_rng, tilt_rng;
  std::array<Rng, 2> force_rng, moment_rng;
  // Constant errors (drawn once).
  std::array<double, 3> gyro_bias_radps{}, gyro_walk_radps{}, accel_bias_mps2{};
  Quat tilt_bias{1, 0, 0, 0};
  std::array<std::array<double, 3>, 2> force_offset_N{};
  std::array<std::array<double, 6>, 2> ft_scale{};
  // Per-sample sigmas.
  double gyro_sigma_radps = 0, walk_sigma_radps = 0, accel_sigma_mps2 = 0, tilt_sigma_rad = 0;
  std::uint64_t imu_samples = 0;
  // The drive's own velocity: encoder at drive rate, differentiated, low-pass.
  bool drive_loop = false;
  std::int64_t drive_every_steps = 1, step_count = 0, last_drive_step = -1;
  double drive_dt_s = 0.0, lowpass_alpha = 1.0;
  std::array<double, kNumJoints> q_enc{}, qd_filt{};
  bool drive_init = false;
  // Sample latency: a ring of the last latency_periods + 1 measurements.
  std::vector<Measured> ring;
  std::size_t ring_pos = 0, ring_count = 0;
  // Drive servo.
  bool servo = false;
  std::size_t delay_len = 0, delay_pos = 0;
  std::array<std::vector<double>, kNumJoints> delay;
  double a1 = 0.0;  // first order: y' = a1 y + (1 - a1) x per step
  Eigen::Matrix2d Ad = Eigen::Matrix2d::Identity();
  Eigen::Vector2d Bd = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector2d, kNumJoints> xs{};
  std::array<double, kNumJoints> lag{};  // actuator_lag_s in series

  double encoder(int j, double q) {
    if (sp.encoder.noise_rad > 0) q += sp.encoder.noise_rad * enc_rng[j].gauss();
    if (sp.encoder.resolution_rad > 0)
      q = std::round(q / sp.encoder.resolution_rad) * sp.encoder.resolution_rad;
    return q;
  }
};

namespace {
// A drive's configuration before the master sends one: its rating, the safe damping.
JointConfig drive_defaults(double tau_rating_Nm) {
  JointConfig c;
  c.tau_max_Nm = tau_rating_Nm;
  c.kd_safe_Nmspr = 20.0;
  return c;
}
}  // namespace

NodeEmulator::NodeEmulator(World& world, const BusMap& map, std::span<CanBus* const> buses,
                           const NodeOptions& options)
    : world_(world), map_(map), opt_(options) {
  for (std::size_t b = 0; b < buses.size() && b < buses_.size(); ++b) buses_[b] = buses[b];
  for (int i = 0; i < kNumNodes; ++i) {
    nodes_[i].id = kAllNodes[i];
    nodes_[i].bus = map.bus_of(kAllNodes[i]);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (opt_.tau_rating_Nm[j] <= 0.0) {
      const bool knee = j == cm::kActLeftKnee || j == cm::kActRightKnee;
      const bool yaw = j == cm::kActLeftHipZ || j == cm::kActRightHipZ;
      opt_.tau_rating_Nm[j] = j >= cm::kNumLegJoints ? cm::kFootTorqueLimit_Nm
                              : knee                 ? cm::kKneeTorqueLimit_Nm
                              : yaw                  ? cm::kHipYawTorqueLimit_Nm
                                                     : cm::kHipTorqueLimit_Nm;
    }
    drives_[j] = Drive{DriveNode(drive_defaults(opt_.tau_rating_Nm[j]))};
  }
  for (auto& v : tx_) v.reserve(64);
  faults_.reserve(16);
  heartbeat_steps_ = std::llround(kHeartbeatPeriod_ms * 1e-3 / world_.step_s());
  next_heartbeat_step_ = heartbeat_steps_;
  init_plant();
}

NodeEmulator::~NodeEmulator() = default;

void NodeEmulator::init_plant() {
  const SensorPlant& sp = opt_.sensors;
  const ActuatorPlant& ap = opt_.actuators;
  const auto& e = sp.encoder;
  const auto& v = sp.joint_velocity;
  const auto& gy = sp.gyro;
  const auto& ac = sp.accel;
  const auto& ah = sp.ahrs;
  const auto& ft = sp.foot_ft;
  const bool sensors = e.resolution_rad > 0 || e.noise_rad > 0 || v.differentiated || v.lowpass_hz > 0 ||
                       v.noise_radps > 0 || gy.noise_density_dps_rthz > 0 || gy.bias_dps > 0 ||
                       gy.bias_instability_dph > 0 || ac.noise_density_ug_rthz > 0 || ac.bias_mg > 0 ||
                       ah.tilt_bias_deg > 0 || ah.tilt_noise_deg > 0 || ah.yaw_drift_deg_per_min != 0 ||
                       ft.force_noise_N > 0 || ft.force_offset_max_N > 0 || ft.moment_noise_Nm > 0 ||
                       ft.scale_error_max > 0 || sp.latency_periods > 0;
  const bool servo = ap.servo_order > 0 || ap.transport_delay_periods > 0 || ap.torque_noise_Nm > 0;
  if (!sensors && !servo) return;  // the ideal plant: nothing below runs
  plant_ = std::make_unique<PlantState>();
  reported_ = std::make_unique<Measured>();
  PlantState& p = *plant_;
  p.sp = sp;
  p.ap = ap;
  const std::uint64_t seed = opt_.seed;
  for (int j = 0; j < kNumJoints; ++j) {
    p.enc_rng[j] = Rng(seed, joint_node(j), kQEncoder);
    p.vel_rng[j] = Rng(seed, joint_node(j), kQVelocity);
    p.tau_rng[j] = Rng(seed, joint_node(j), kQTorque);
  }
  p.gyro_rng = Rng(seed, kImuNode, kQGyroNoise);
  p.walk_rng = Rng(seed, kImuNode, kQGyroWalk);
  p.accel_rng = Rng(seed, kImuNode, kQAccelNoise);
  p.tilt_rng = Rng(seed, kImuNode, kQTiltNoise);
  const double period_s = stride::tables::kControlPeriod_s;
  const double rate_hz = 1.0 / period_s;  // every sensor reports once per SYNC
  // Noise density -> per-sample sigma at the sampling rate: sigma = density * sqrt(rate).
  p.gyro_sigma_radps = gy.noise_density_dps_rthz * std::sqrt(rate_hz) * kDeg;
  p.accel_sigma_mps2 = ac.noise_density_ug_rthz * 1e-6 * kG_mps2 * std::sqrt(rate_hz);
  // Bias random walk K [deg/h/sqrt(h)]: per sample, K * sqrt(dt) in deg/h, converted to rad/s.
  p.walk_sigma_radps = gy.bias_instability_dph * std::sqrt(period_s / 3600.0) / 3600.0 * kDeg;
  p.tilt_sigma_rad = ah.tilt_noise_deg * kDeg;
  {
    Rng bias(seed, kImuNode, kQGyroBias), abias(seed, kImuNode, kQAccelBias), tb(seed, kImuNode, kQTiltBias);
    for (int i = 0; i < 3; ++i) {
      p.gyro_bias_radps[i] = gy.bias_dps * kDeg * bias.sign();
      p.accel_bias_mps2[i] = ac.bias_mg * 1e-3 * kG_mps2 * abias.sign();
    }
    const double az = 2.0 * M_PI * tb.uniform(), th = ah.tilt_bias_deg * kDeg;  // a horizontal axis
    p.tilt_bias = from_rotvec(th * std::cos(az), th * std::sin(az), 0.0);
  }
  for (int side = 0; side < 2; ++side) {
    const std::uint8_t node = side == 0 ? kFootLeftNode : kFootRightNode;
    p.force_rng[side] = Rng(seed, node, kQForceNoise);
    p.moment_rng[side] = Rng(seed, node, kQMomentNoise);
    Rng off(seed, node, kQForceOffset), sc(seed, node, kQScale);
    for (int i = 0; i < 3; ++i) p.force_offset_N[side][i] = off.symmetric(ft.force_offset_max_N);
    for (int i = 0; i < 6; ++i) p.ft_scale[side][i] = 1.0 + sc.symmetric(ft.scale_error_max);
  }
  // The drive's own loop (whole integration steps per drive sample).
  const double h = world_.step_s();
  p.drive_loop = v.differentiated || v.lowpass_hz > 0;
  p.drive_every_steps = std::max<std::int64_t>(1, std::llround(1.0 / (v.drive_rate_hz * h)));
  p.drive_dt_s = double(p.drive_every_steps) * h;
  p.lowpass_alpha = v.lowpass_hz > 0 ? 1.0 - std::exp(-2.0 * M_PI * v.lowpass_hz * p.drive_dt_s) : 1.0;
  p.ring.assign(static_cast<std::size_t>(sp.latency_periods) + 1, Measured{});
  // Servo: exact discretisation of the continuous servo for a torque held over each step.
  p.servo = servo;
  const std::int64_t spp = std::llround(period_s / h);
  p.delay_len = static_cast<std::size_t>(ap.transport_delay_periods * spp);
  for (auto& d : p.delay) d.assign(p.delay_len, 0.0);
  const double wn = 2.0 * M_PI * ap.bandwidth_hz;
  if (ap.servo_order == 1) p.a1 = std::exp(-wn * h);
  if (ap.servo_order == 2) {
    // [y, y']' = A [y, y'] + B x with A = [0 1; -wn^2 -2 zeta wn], B = [0; wn^2]:
    // exp([A B; 0 0] h) = [Ad Bd; 0 1].
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    m(0, 1) = 1.0;
    m(1, 0) = -wn * wn;
    m(1, 1) = -2.0 * ap.damping * wn;
    m(1, 2) = wn * wn;
    const Eigen::Matrix3d e3 = (m * h).exp();
    p.Ad = e3.topLeftCorner<2, 2>();
    p.Bd = e3.topRightCorner<2, 1>();
  }
  for (auto& x : p.xs) x.setZero();
}

namespace {
// Angle and rate of drive j: a leg joint's model coordinate, or a rigid foot's ankle
// (actuators 8..11: left roll, left pitch, right roll, right pitch; 0 with point feet).
double drive_angle_rad(const GroundTruth& g, int j) {
  if (j < cm::kNumLegJoints) return g.q[cm::u_of_actuator(j) + 1];
  const int a = j - cm::kNumLegJoints;
  return g.ankle_q_rad[a / 2][a % 2];
}
double drive_rate_radps(const GroundTruth& g, int j) {
  if (j < cm::kNumLegJoints) return g.u[cm::u_of_actuator(j)];
  const int a = j - cm::kNumLegJoints;
  return g.ankle_u_radps[a / 2][a % 2];
}
}  // namespace

void NodeEmulator::sample_plant(const GroundTruth& g, Measured& m) {
  PlantState& p = *plant_;
  const SensorPlant& sp = p.sp;
  for (int j = 0; j < kNumJoints; ++j) {
    const bool leg = j < cm::kNumLegJoints;
    const double q = drive_angle_rad(g, j);
    double qd = drive_rate_radps(g, j);
    m.tau[j] = leg ? tau_actual_[j] : g.tau_applied[j];
    if (!leg) {  // an ankle drive: its encoder, its true rate (point feet: no ankle, exactly 0)
      m.q[j] = q == 0.0 ? 0.0 : p.encoder(j, q);
      m.qd[j] = qd;
      continue;
    }
    // The drive reports its latest own encoder reading (taken now if its loop sampled at
    // this step), else reads the encoder now.
    m.q[j] = p.drive_loop && p.drive_init && p.last_drive_step == g.steps ? p.q_enc[j] : p.encoder(j, q);
    if (p.drive_loop) qd = p.drive_init ? p.qd_filt[j] : 0.0;
    if (sp.joint_velocity.noise_radps > 0) qd += sp.joint_velocity.noise_radps * p.vel_rng[j].gauss();
    m.qd[j] = qd;
  }
  ++p.imu_samples;
  for (int i = 0; i < 3; ++i) {
    double w = g.omega_T_radps[i], f = g.f_T_imu_mps2[i];
    if (p.walk_sigma_radps > 0) p.gyro_walk_radps[i] += p.walk_sigma_radps * p.walk_rng.gauss();
    w += p.gyro_bias_radps[i] + p.gyro_walk_radps[i];
    if (p.gyro_sigma_radps > 0) w += p.gyro_sigma_radps * p.gyro_rng.gauss();
    f += p.accel_bias_mps2[i];
    if (p.accel_sigma_mps2 > 0) f += p.accel_sigma_mps2 * p.accel_rng.gauss();
    m.gyro[i] = w;
    m.accel[i] = f;
  }
  Quat q = g.quat_WT;
  const auto& ah = sp.ahrs;
  if (ah.tilt_bias_deg > 0 || ah.tilt_noise_deg > 0 || ah.yaw_drift_deg_per_min != 0) {
    // Errors as a rotation in the world frame: q_reported = yaw(t) * noise * bias * q_true.
    Quat e = p.tilt_bias;
    if (p.tilt_sigma_rad > 0) {
      const double nx = p.tilt_sigma_rad * p.tilt_rng.gauss(), ny = p.tilt_sigma_rad * p.tilt_rng.gauss();
      e = qmul(from_rotvec(nx, ny, 0.0), e);
    }
    const double t_s = double(p.imu_samples) * stride::tables::kControlPeriod_s;  // the IMU's own clock
    if (ah.yaw_drift_deg_per_min != 0)
      e = qmul(from_rotvec(0.0, 0.0, ah.yaw_drift_deg_per_min / 60.0 * t_s * kDeg), e);
    q = qmul(e, q);
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= n;
  }
  m.quat = q;
  const auto& ft = sp.foot_ft;
  for (int side = 0; side < 2; ++side) {
    for (int i = 0; i < 3; ++i) {
      double f = g.foot[side].f_W_N[i], t = g.foot[side].tau_W_Nm[i];
      if (ft.scale_error_max > 0) {
        f *= p.ft_scale[side][i];
        t *= p.ft_scale[side][3 + i];
      }
      f += p.force_offset_N[side][i];
      if (ft.force_noise_N > 0) f += ft.force_noise_N * p.force_rng[side].gauss();
      if (ft.moment_noise_Nm > 0) t += ft.moment_noise_Nm * p.moment_rng[side].gauss();
      m.force[side][i] = f;
      m.moment[side][i] = t;
    }
  }
}

void NodeEmulator::drive_sample() {
  PlantState& p = *plant_;
  if (!p.drive_loop || ++p.step_count % p.drive_every_steps != 0) return;
  std::array<double, 15> gq;
  std::array<double, 14> gu;
  world_.generalized_state(&gq,
                           &gu);  // not truth(): its force stage at 2 kHz would cost more than the physics
  for (int j = 0; j < cm::kNumLegJoints; ++j) {
    const double q = p.encoder(j, gq[cm::u_of_actuator(j) + 1]);
    const double raw = p.sp.joint_velocity.differentiated
                           ? (p.drive_init ? (q - p.q_enc[j]) / p.drive_dt_s : 0.0)
                           : gu[cm::u_of_actuator(j)];
    p.q_enc[j] = q;
    p.qd_filt[j] = p.drive_init || !p.sp.joint_velocity.differentiated
                       ? p.qd_filt[j] + p.lowpass_alpha * (raw - p.qd_filt[j])
                       : 0.0;
  }
  p.drive_init = true;
  p.last_drive_step = world_.steps();
}

void NodeEmulator::update_servos() {
  PlantState& p = *plant_;
  const ActuatorPlant& ap = p.ap;
  const double h = world_.step_s();
  const double alpha = opt_.actuator_lag_s > 0 ? 1.0 - std::exp(-h / opt_.actuator_lag_s) : 1.0;
  for (int j = 0; j < kNumJoints; ++j) {
    double x = drives_[j].tau_target_Nm;
    if (p.delay_len > 0) std::swap(x, p.delay[j][p.delay_pos]);  // x: the target delay_len steps ago
    double y = x;
    if (ap.servo_order == 1) {
      y = p.xs[j][0];  // the servo's output at the start of the step, held over it
      p.xs[j][0] = p.a1 * p.xs[j][0] + (1.0 - p.a1) * x;
    } else if (ap.servo_order == 2) {
      y = p.xs[j][0];
      p.xs[j] = p.Ad * p.xs[j] + p.Bd * x;
    }
    if (opt_.actuator_lag_s > 0) {
      p.lag[j] += alpha * (y - p.lag[j]);
      y = p.lag[j];
    }
    if (ap.torque_noise_Nm > 0) y += ap.torque_noise_Nm * p.tau_rng[j].gauss();
    tau_actual_[j] = y;
  }
  if (p.delay_len > 0) p.delay_pos = (p.delay_pos + 1) % p.delay_len;
}

void NodeEmulator::boot() {
  for (int i = 0; i < kNumNodes; ++i) {
    nodes_[i].nmt = NmtState::kBootUp;
    heartbeat(i);
    nodes_[i].nmt = NmtState::kPreOperational;  // CiA 301: boot-up then pre-operational
  }
  flush();
}

void NodeEmulator::add_fault(const NodeFault& fault) {
  faults_.push_back(fault);
  update_faults();
}

void NodeEmulator::update_faults() {
  const double t = world_.time_s();
  std::array<bool, kNumNodes> was_sensor_fault{};
  for (int i = 0; i < kNumNodes; ++i) was_sensor_fault[i] = nodes_[i].sensor_fault;
  for (Node& n : nodes_) n.silent = n.sensor_fault = false;
  std::array<bool, kNumJoints> drive_fault{};
  for (const NodeFault& f : faults_) {
    if (t < f.t_start_s || t >= f.t_start_s + f.duration_s) continue;
    const int ni = node_index(f.node);
    if (ni < 0) continue;
    switch (f.kind) {
      case NodeFault::Kind::kSilent:
        nodes_[ni].silent = true;
        break;
      case NodeFault::Kind::kSensorFault:
        nodes_[ni].sensor_fault = true;
        break;
      case NodeFault::Kind::kDriveFault:
        if (joint_of_node(f.node) >= 0) drive_fault[joint_of_node(f.node)] = true;
        break;
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const DriveEmcy e = drives_[j].node.set_fault(drive_fault[j], static_cast<std::uint32_t>(j));
    if (e.send) emcy(node_index(joint_node(j)), e.code, e.detail);
  }
  for (int i = 0; i < kNumNodes; ++i) {
    if (nodes_[i].sensor_fault && !was_sensor_fault[i]) emcy(i, EmcyCode::kSensorFault);
    if (!nodes_[i].sensor_fault && was_sensor_fault[i]) emcy(i, EmcyCode::kNoError);
  }
}

void NodeEmulator::send(int ni, const CanFrame& f) {
  const Node& n = nodes_[ni];
  if (n.silent || n.bus < 0) return;
  tx_[n.bus].push_back(f);
}

void NodeEmulator::emcy(int ni, EmcyCode code, std::uint32_t detail) {
  Emcy e;
  e.code = code;
  e.error_register = code == EmcyCode::kNoError ? 0 : 0x01;  // 1001h bit 0: generic error
  const int j = joint_of_node(nodes_[ni].id);
  e.state =
      j >= 0 ? static_cast<std::uint8_t>(drives_[j].node.state()) : static_cast<std::uint8_t>(nodes_[ni].nmt);
  e.detail = detail;
  CanFrame f;
  if (encode(nodes_[ni].id, e, f) == EncodeError::kOk) {
    send(ni, f);
    if (!nodes_[ni].silent) ++emcy_count_;
  }
}

void NodeEmulator::heartbeat(int ni) {
  Heartbeat hb;
  hb.state = nodes_[ni].nmt;
  CanFrame f;
  if (encode(nodes_[ni].id, hb, f) == EncodeError::kOk) send(ni, f);
}

void NodeEmulator::nmt_command(int ni, NmtCommand c) {
  Node& n = nodes_[ni];
  const int j = joint_of_node(n.id);
  if (nmt_is_reset(c)) {
    n.nmt = NmtState::kBootUp;
    heartbeat(ni);
  }
  n.nmt = nmt_after(c);
  if (j >= 0) {
    Drive& d = drives_[j];
    if (c == NmtCommand::kResetNode) {
      d.saturated = false;
      d.tau_target_Nm = 0.0;
    }
    d.node.on_nmt(c, n.nmt);
  }
}

void NodeEmulator::handle(int bus, const CanFrame& f) {
  Message m;
  if (decode(f, m, &codec_) != DecodeError::kOk) return;  // a real node drops bad frames
  const auto on_this_bus = [&](int ni) { return nodes_[ni].bus == bus && !nodes_[ni].silent; };
  switch (m.id.kind) {
    case MsgKind::kNmt:
      if (m.nmt.node == 0)
        bus_stopped_[bus] = m.nmt.command == NmtCommand::kStop || m.nmt.command == NmtCommand::kResetNode;
      for (int i = 0; i < kNumNodes; ++i)
        if (on_this_bus(i) && (m.nmt.node == 0 || m.nmt.node == nodes_[i].id)) nmt_command(i, m.nmt.command);
      break;
    case MsgKind::kEstop:
      for (int i = 0; i < kNumNodes; ++i) {
        if (!on_this_bus(i)) continue;
        const int j = joint_of_node(nodes_[i].id);
        if (j < 0) continue;
        const DriveEmcy e = drives_[j].node.on_estop(m.estop.reason);
        if (!e.send) continue;
        drives_[j].tau_target_Nm = 0.0;
        emcy(i, e.code, e.detail);
      }
      break;
    case MsgKind::kJointConfig: {
      const int ni = node_index(m.id.node);
      const int j = joint_of_node(m.id.node);
      if (ni < 0 || j < 0 || !on_this_bus(ni)) break;
      DriveNode& d = drives_[j].node;
      d.on_config(m.joint_config);
      CanFrame ack;
      if (encode(m.id.node, d.config(), true, ack) == EncodeError::kOk) send(ni, ack);
      break;
    }
    case MsgKind::kJointCommand: {
      const int ni = node_index(m.id.node);
      const int j = joint_of_node(m.id.node);
      if (ni < 0 || j < 0 || !on_this_bus(ni)) break;
      drives_[j].node.on_command(m.joint_command);
      break;
    }
    case MsgKind::kSync:
      on_sync(bus, m.sync.counter);
      break;
    default:
      break;  // other masters' or nodes' frames
  }
}

bool NodeEmulator::master_stopped() const {
  bool any = false;
  for (int b = 0; b < map_.num_buses; ++b) {
    if (buses_[b] == nullptr) continue;
    if (!bus_stopped_[b]) return false;
    any = true;
  }
  return any;
}

bool NodeEmulator::sync_seen_on_all_buses() const {
  for (int b = 0; b < map_.num_buses; ++b)
    if (buses_[b] != nullptr && bus_sync_[b] != last_sync_) return false;
  return true;
}

void NodeEmulator::on_sync(int bus, std::uint8_t counter) {
  // One sample per SYNC period, whatever order the buses deliver their SYNCs in (a
  // torque latched on one bus must not change what another bus's sensors report).
  bus_sync_[bus] = counter;
  last_sync_t_s_ = world_.time_s();
  if (sampled_counter_ != counter || counter == 0) {
    sample_ = world_.truth();
    sampled_counter_ = counter;
    if (plant_) {  // measure now; report the measurement latency_periods SYNCs old
      PlantState& p = *plant_;
      sample_plant(sample_, p.ring[p.ring_pos]);
      const std::size_t n = p.ring.size();
      p.ring_count = std::min(p.ring_count + 1, n);
      *reported_ = p.ring[p.ring_count < n ? 0 : (p.ring_pos + 1) % n];
      p.ring_pos = (p.ring_pos + 1) % n;
    }
  }
  const GroundTruth& g = sample_;
  const Measured* meas = plant_ ? reported_.get() : nullptr;
  CanFrame f;
  for (int ni = 0; ni < kNumNodes; ++ni) {
    Node& n = nodes_[ni];
    if (n.bus != bus || n.silent) continue;
    const int j = joint_of_node(n.id);
    if (j >= 0) {
      Drive& d = drives_[j];
      // 1. Latch the command meant for this SYNC.
      const DriveEmcy e = d.node.on_sync(counter, n.nmt == NmtState::kOperational);
      if (e.send) emcy(ni, e.code, e.detail);
      // 2. The torque it will produce from now on.
      const bool leg = j < cm::kNumLegJoints;
      const double qd = drive_rate_radps(g, j);
      const double tau_max =
          std::min(d.node.config().tau_max_Nm > 0 ? d.node.config().tau_max_Nm : opt_.tau_rating_Nm[j],
                   opt_.tau_rating_Nm[j]);
      const double tau = d.node.torque_demand_Nm(qd);  // kTorque: the latched command, held while stale
      d.saturated = std::fabs(tau) > tau_max;
      d.tau_target_Nm = std::clamp(tau, -tau_max, tau_max);
      // 3. Sample and report (the values at this SYNC).
      if (n.nmt != NmtState::kOperational) continue;
      JointState s;
      bool clipped = false;
      if (meas != nullptr) {
        s.q_rad = sat(meas->q[j], kScaleAngle_rad, clipped);
        s.qd_radps = sat(meas->qd[j], kScaleJointVel_radps, clipped);
        s.tau_Nm = sat(meas->tau[j], kScaleTorque_Nm, clipped);
      } else {
        s.q_rad = sat(drive_angle_rad(g, j), kScaleAngle_rad, clipped);
        s.qd_radps = sat(qd, kScaleJointVel_radps, clipped);
        s.tau_Nm = sat(leg ? tau_actual_[j] : g.tau_applied[j], kScaleTorque_Nm, clipped);
      }
      s.state = d.node.state();
      s.flags = kJsPressureOk | (d.saturated ? kJsSaturated : 0) | (d.node.cmd_stale() ? kJsCmdStale : 0);
      s.sync_counter = counter;
      if (encode(n.id, s, f) == EncodeError::kOk) send(ni, f);
    } else if (n.nmt == NmtState::kOperational && n.id == kImuNode) {
      bool clipped = false;
      ImuGyro gy;
      ImuAccel ac;
      ImuQuat qu;
      for (int i = 0; i < 3; ++i) {
        gy.w_I_radps[i] = sat(meas ? meas->gyro[i] : g.omega_T_radps[i], kScaleGyro_radps, clipped);
        ac.f_I_mps2[i] = sat(meas ? meas->accel[i] : g.f_T_imu_mps2[i], kScaleAccel_mps2, clipped);
      }
      for (int i = 0; i < 4; ++i) qu.q_WI[i] = meas ? meas->quat[i] : g.quat_WT[i];
      if (qu.q_WI[0] < 0)  // same rotation; keep w >= 0 (the int16 field carries 1.0 exactly)
        for (double& c : qu.q_WI) c = -c;
      const std::uint8_t st = (n.sensor_fault ? 0 : kImuOk) | (clipped ? kImuSaturated : 0);
      gy.status = ac.status = st;
      gy.sync_counter = ac.sync_counter = counter;
      if (encode(gy, f) == EncodeError::kOk) send(ni, f);
      if (encode(ac, f) == EncodeError::kOk) send(ni, f);
      if (encode(qu, f) == EncodeError::kOk) send(ni, f);
    } else if (n.nmt == NmtState::kOperational) {
      const int side = n.id == kFootLeftNode ? 0 : 1;
      const FootTruth& ft = g.foot[side];
      bool clipped = false;
      FootForce ff;
      FootMoment fm;
      const std::array<double, 3>& f_N = meas ? meas->force[side] : ft.f_W_N;
      const std::array<double, 3>& tau_Nm = meas ? meas->moment[side] : ft.tau_W_Nm;
      for (int i = 0; i < 3; ++i) {
        ff.f_N[i] = sat(f_N[i], kScaleForce_N, clipped);
        fm.tau_Nm[i] = sat(tau_Nm[i], kScaleMoment_Nm, clipped);
      }
      const std::uint8_t st = (n.sensor_fault ? 0 : kFootOk) | (clipped ? kFootSaturated : 0) |
                              (f_N[2] > opt_.foot_contact_threshold_N ? kFootContact : 0);
      ff.status = fm.status = st;
      ff.sync_counter = fm.sync_counter = counter;
      if (encode(n.id, ff, f) == EncodeError::kOk) send(ni, f);
      if (encode(n.id, fm, f) == EncodeError::kOk) send(ni, f);
    }
  }
}

int NodeEmulator::poll() {
  update_faults();
  int periods = 0;
  for (int b = 0; b < map_.num_buses; ++b) {
    CanBus* bus = buses_[b];
    if (bus == nullptr) continue;
    for (int guard = 0; guard < 64; ++guard) {
      const IoResult r = bus->read(rx_);
      for (std::uint32_t i = 0; i < r.count; ++i) {
        const CanFrame& f = rx_[i];
        if (tap_) tap_(FrameEvent{world_.time_s(), b, false, f});
        if (f.id == kCobSync && f.len == 1 && f.flags == 0 && f.data[0] != last_sync_ && f.data[0] >= 1 &&
            f.data[0] <= kSyncCounterMax) {
          const int delta =
              last_sync_ == 0 ? 1 : (f.data[0] - last_sync_ + kSyncCounterMax) % kSyncCounterMax;
          // More than half the counter range ahead = an older SYNC still queued on another
          // bus (buses are read one after the other): not a new period.
          if (delta <= kSyncCounterMax / 2) {
            periods += delta;
            syncs_ += static_cast<std::uint64_t>(delta);
            last_sync_ = f.data[0];
          }
        }
        handle(b, f);
      }
      if (r.count < rx_.size()) break;
    }
  }
  if (opt_.actuator_lag_s <= 0 &&
      !(plant_ && plant_->servo))  // no lag: the latched torque acts from this SYNC on
    for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] = drives_[j].tau_target_Nm;
  apply_torques();
  flush();
  return periods;
}

void NodeEmulator::apply_torques() { world_.set_actuator_torques(tau_actual_); }

void NodeEmulator::update_targets() {
  if (plant_ && plant_->servo) {
    update_servos();
    return;
  }
  const double h = world_.step_s();
  const double alpha = opt_.actuator_lag_s > 0 ? 1.0 - std::exp(-h / opt_.actuator_lag_s) : 1.0;
  for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] += alpha * (drives_[j].tau_target_Nm - tau_actual_[j]);
  if (alpha == 1.0)
    for (int j = 0; j < kNumJoints; ++j) tau_actual_[j] = drives_[j].tau_target_Nm;
}

void NodeEmulator::advance_steps(std::int64_t n) {
  const GroundTruth* g = nullptr;
  for (std::int64_t i = 0; i < n; ++i) {
    // Damping drives follow the velocity within the period (the drive's own loop).
    bool damping = false;
    for (int j = 0; j < cm::kNumLegJoints; ++j) damping |= drives_[j].node.state() == DriveState::kDamping;
    if (damping) {
      g = &world_.truth();
      for (int j = 0; j < cm::kNumLegJoints; ++j)
        if (drives_[j].node.state() == DriveState::kDamping)
          drives_[j].tau_target_Nm =
              std::clamp(-drives_[j].node.config().kd_safe_Nmspr * g->u[cm::u_of_actuator(j)],
                         -opt_.tau_rating_Nm[j], opt_.tau_rating_Nm[j]);
    }
    update_targets();
    apply_torques();
    world_.step(1);
    if (plant_) drive_sample();
    sync_loss_check();
    const std::int64_t steps = std::llround(world_.time_s() / world_.step_s());
    if (!external_heartbeat_clock_ && steps >= next_heartbeat_step_) {
      next_heartbeat_step_ += heartbeat_steps_;
      update_faults();
      for (int ni = 0; ni < kNumNodes; ++ni) heartbeat(ni);
      flush();
    }
  }
}

void NodeEmulator::sync_loss_check() {
  // PROTOCOL.md section 4: a drive that saw no SYNC for the consumer time drops to damping
  // (EMCY 0x8130). Only real-time runs get here: in lockstep the world advances per SYNC.
  if (last_sync_t_s_ < 0.0 || world_.time_s() - last_sync_t_s_ <= kHeartbeatTimeout_ms * 1e-3 + 1e-9) return;
  bool any = false;
  for (int j = 0; j < kNumJoints; ++j) {
    const int ni = node_index(joint_node(j));
    if (nodes_[ni].silent) continue;
    const DriveEmcy e = drives_[j].node.on_sync_lost(static_cast<std::uint32_t>(j));
    if (!e.send) continue;
    emcy(ni, e.code, e.detail);
    any = true;
  }
  if (any) flush();
}

void NodeEmulator::service_heartbeats(double t_s) {
  if (!external_heartbeat_clock_) {
    external_heartbeat_clock_ = true;
    next_heartbeat_s_ = t_s + kHeartbeatPeriod_ms * 1e-3;
    return;
  }
  if (t_s + 1e-9 < next_heartbeat_s_) return;
  next_heartbeat_s_ += kHeartbeatPeriod_ms * 1e-3;
  if (next_heartbeat_s_ <= t_s) next_heartbeat_s_ = t_s + kHeartbeatPeriod_ms * 1e-3;
  update_faults();
  // Queued, not sent: they go out with the next poll(), ahead of that SYNC's answers, so a
  // lockstep master reads them in a fixed cycle (not whenever the integration ends).
  for (int ni = 0; ni < kNumNodes; ++ni) heartbeat(ni);
}

void NodeEmulator::advance_period() {
  advance_steps(std::llround(stride::tables::kControlPeriod_s / world_.step_s()));
}

void NodeEmulator::flush() {
  for (int b = 0; b < map_.num_buses; ++b) {
    auto& v = tx_[b];
    if (v.empty() || buses_[b] == nullptr) {
      v.clear();
      continue;
    }
    if (tap_)
      for (const CanFrame& f : v) tap_(FrameEvent{world_.time_s(), b, true, f});
    (void)buses_[b]->write(std::span<const CanFrame>(v.data(), v.size()));
    v.clear();
  }
}

}  // namespace stride::simhost
