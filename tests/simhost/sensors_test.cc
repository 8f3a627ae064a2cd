// The plant's sensor and drive fields, each measured from the CAN frames the emulated
// nodes send (decoded with drivers/protocol), against the world's ground truth at the
// same SYNC: noise sigmas, biases, quantisation, latency, the drive's differentiated
// velocity (noise and lag), the AHRS's errors, foot F/T errors, the torque servo's
// bandwidth, transport delay and torque noise; and the CAN layer's retransmissions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>

#include "stride/core/model/robot_indices.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/simhost/fault_bus.h"
#include "stride/simhost/nodes.h"
#include "stride/simhost/plant.h"
#include "stride/tables/constants.h"

namespace stride::simhost {
namespace {

using namespace stride::drivers;
using namespace stride::drivers::proto;
namespace cm = stride::core::model;

constexpr double kDegRad = M_PI / 180.0;
constexpr double kPeriod = stride::tables::kControlPeriod_s;

BusMap oneBus() {
  BusMap m = default_bus_map();
  m.num_buses = 1;
  for (auto& b : m.bus_of_node) b = 0;
  return m;
}

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double mean() const { return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }
  double sd() const {
    const double m = mean();
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / double(v.size() - 1));
  }
};

// What one SYNC's frames reported, with the truth the world had at that SYNC.
struct Sample {
  GroundTruth truth;
  std::map<int, JointState> joint;  // by joint index
  ImuGyro gyro{};
  ImuAccel accel{};
  ImuQuat quat{};
  std::array<FootForce, 2> force{};
  std::array<FootMoment, 2> moment{};
};

class Rig {
 public:
  explicit Rig(const NodeOptions& o)
      : hub("t", 65536, false), master(hub.attach("master")), sim(hub.attach("sim")) {
    world.reset_standing();
    CanBus* p[1] = {sim.get()};
    nodes = std::make_unique<NodeEmulator>(world, oneBus(), std::span<CanBus* const>(p, 1), o);
    configure();
    send_nmt(NmtCommand::kStart);
    nodes->poll();
    drain();
  }
  void send(const CanFrame& f) { ASSERT_EQ(master->write(std::span<const CanFrame>(&f, 1)).count, 1u); }
  void send_nmt(NmtCommand c) {
    CanFrame f;
    ASSERT_EQ(encode(Nmt{c, 0}, f), EncodeError::kOk);
    send(f);
  }
  void configure() {
    for (int j = 0; j < kNumJoints; ++j) {
      JointConfig c;
      c.tau_max_Nm = 300.0;
      c.kd_safe_Nmspr = 10.0;
      c.cmd_timeout_syncs = 200;
      CanFrame f;
      ASSERT_EQ(encode(joint_node(j), c, false, f), EncodeError::kOk);
      send(f);
    }
  }
  void command(int joint, JointControl ctl, double tau) {
    JointCommand jc;
    jc.control = ctl;
    jc.tau_Nm = tau;
    jc.sync_counter = next_counter();
    CanFrame f;
    ASSERT_EQ(encode(joint_node(joint), jc, f), EncodeError::kOk);
    send(f);
  }
  std::uint8_t next_counter() const { return static_cast<std::uint8_t>(counter_ % kSyncCounterMax + 1); }
  // Enables every drive (two SYNCs).
  void enable() {
    for (int j = 0; j < kNumJoints; ++j) command(j, JointControl::kEnableRequest, 0.0);
    sync();
    for (int j = 0; j < kNumJoints; ++j) command(j, JointControl::kTorque, 0.0);
    sync();
  }
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> out;
    std::array<CanFrame, 64> buf;
    for (;;) {
      const IoResult r = master->read(buf);
      out.insert(out.end(), buf.begin(), buf.begin() + r.count);
      if (r.count < buf.size()) break;
    }
    return out;
  }
  // One SYNC: the nodes sample and answer; returns what they said. advance: then one period.
  Sample sync(bool advance = false) {
    Sample s;
    s.truth = world.truth();
    CanFrame f;
    const std::uint8_t c = next_counter();
    ++counter_;
    EXPECT_EQ(encode(Sync{c}, f), EncodeError::kOk);
    send(f);
    nodes->poll();
    for (const CanFrame& fr : drain()) {
      Message m;
      if (decode(fr, m) != DecodeError::kOk) continue;
      switch (m.id.kind) {
        case MsgKind::kJointState:
          s.joint[joint_of_node(m.id.node)] = m.joint_state;
          break;
        case MsgKind::kImuGyro:
          s.gyro = m.imu_gyro;
          break;
        case MsgKind::kImuAccel:
          s.accel = m.imu_accel;
          break;
        case MsgKind::kImuQuat:
          s.quat = m.imu_quat;
          break;
        case MsgKind::kFootForce:
          s.force[m.id.node == kFootLeftNode ? 0 : 1] = m.foot_force;
          break;
        case MsgKind::kFootMoment:
          s.moment[m.id.node == kFootLeftNode ? 0 : 1] = m.foot_moment;
          break;
        default:
          break;
      }
    }
    if (advance) nodes->advance_period();
    return s;
  }

  World world;
  InProcessHub hub;
  std::unique_ptr<InProcessBus> master, sim;
  std::unique_ptr<NodeEmulator> nodes;
  int counter_ = 0;
};

double true_q(const GroundTruth& g, int j) { return g.q[cm::u_of_actuator(j) + 1]; }
double true_qd(const GroundTruth& g, int j) { return g.u[cm::u_of_actuator(j)]; }

// Rotation angle of q_a * conj(q_b) [rad] and its axis's components.
std::array<double, 4> rel(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  const std::array<double, 4> c{b[0], -b[1], -b[2], -b[3]};
  std::array<double, 4> r{a[0] * c[0] - a[1] * c[1] - a[2] * c[2] - a[3] * c[3],
                          a[0] * c[1] + a[1] * c[0] + a[2] * c[3] - a[3] * c[2],
                          a[0] * c[2] - a[1] * c[3] + a[2] * c[0] + a[3] * c[1],
                          a[0] * c[3] + a[1] * c[2] - a[2] * c[1] + a[3] * c[0]};
  if (r[0] < 0)
    for (double& x : r) x = -x;
  return r;
}

constexpr int kN = 3000;  // samples per sigma: the estimate's own spread is 1/sqrt(2N) = 1.3 %

TEST(Sensors, EncoderNoiseAndQuantisation) {
  NodeOptions o;
  o.sensors.encoder.noise_rad = 2e-3;
  Rig rig(o);
  Stats e;
  for (int k = 0; k < kN; ++k) {
    Sample s = rig.sync();
    e.add(s.joint.at(3).q_rad - true_q(s.truth, 3));
  }
  std::printf("encoder noise: configured 2e-3 rad, measured %.4g rad (mean %.2g, %d samples)\n", e.sd(),
              e.mean(), kN);
  EXPECT_NEAR(e.sd(), 2e-3, 0.1 * 2e-3);
  EXPECT_NEAR(e.mean(), 0.0, 5.0 * 2e-3 / std::sqrt(kN));

  NodeOptions q;
  q.sensors.encoder.noise_rad = 5e-3;
  q.sensors.encoder.resolution_rad = 2e-3;
  Rig rq(q);
  std::set<long> levels;
  for (int k = 0; k < 500; ++k) {
    const double v = rq.sync().joint.at(3).q_rad;
    const double steps = v / 2e-3;
    EXPECT_NEAR(steps, std::round(steps), 0.5e-4 / 2e-3 + 1e-9) << v;  // on the grid, within the frame's LSB
    levels.insert(std::lround(steps));
  }
  std::printf("encoder quantisation: configured 2e-3 rad, %zu distinct levels, all on the 2e-3 grid\n",
              levels.size());
  EXPECT_GT(levels.size(), 4u);
}

TEST(Sensors, GyroNoiseBiasAndRandomWalk) {
  NodeOptions o;
  o.sensors.gyro.noise_density_dps_rthz = 0.05;  // sigma = 0.05 * sqrt(400) = 1 deg/s
  o.sensors.gyro.bias_dps = 2.0;
  Rig rig(o);
  std::array<Stats, 3> e;
  for (int k = 0; k < kN; ++k) {
    Sample s = rig.sync();
    for (int i = 0; i < 3; ++i) e[i].add((s.gyro.w_I_radps[i] - s.truth.omega_T_radps[i]) / kDegRad);
  }
  for (int i = 0; i < 3; ++i) {
    std::printf(
        "gyro axis %d: sigma configured 1.000 deg/s measured %.3f; |bias| configured 2.000 measured %.3f\n",
        i, e[i].sd(), std::fabs(e[i].mean()));
    EXPECT_NEAR(e[i].sd(), 1.0, 0.1);
    EXPECT_NEAR(std::fabs(e[i].mean()), 2.0, 5.0 / std::sqrt(kN));
  }
  // Bias random walk alone: increments of sigma K sqrt(dt) (K in deg/h/sqrt(h)).
  NodeOptions w;
  w.sensors.gyro.bias_instability_dph = 3.6e6;  // per sample 3.6e6 * sqrt(2.5e-3/3600) / 3600 = 0.833 deg/s
  Rig rw(w);
  const double expect = 3.6e6 * std::sqrt(kPeriod / 3600.0) / 3600.0;
  Stats inc;
  double prev = rw.sync().gyro.w_I_radps[0];
  for (int k = 0; k < kN; ++k) {
    const double v = rw.sync().gyro.w_I_radps[0];
    inc.add((v - prev) / kDegRad);
    prev = v;
  }
  std::printf("gyro bias random walk: increment sigma configured %.3f deg/s measured %.3f\n", expect,
              inc.sd());
  EXPECT_NEAR(inc.sd(), expect, 0.1 * expect);
}

TEST(Sensors, AccelNoiseAndBias) {
  NodeOptions o;
  o.sensors.accel.noise_density_ug_rthz = 2000.0;  // sigma = 2000e-6 g * 20 = 0.392 m/s^2
  o.sensors.accel.bias_mg = 50.0;                  // 0.490 m/s^2
  Rig rig(o);
  const double sigma = 2000e-6 * 9.80665 * 20.0, bias = 0.05 * 9.80665;
  std::array<Stats, 3> e;
  for (int k = 0; k < kN; ++k) {
    Sample s = rig.sync();
    for (int i = 0; i < 3; ++i) e[i].add(s.accel.f_I_mps2[i] - s.truth.f_T_imu_mps2[i]);
  }
  for (int i = 0; i < 3; ++i) {
    std::printf(
        "accel axis %d: sigma configured %.3f m/s2 measured %.3f; |bias| configured %.3f measured %.3f\n", i,
        sigma, e[i].sd(), bias, std::fabs(e[i].mean()));
    EXPECT_NEAR(e[i].sd(), sigma, 0.1 * sigma);
    EXPECT_NEAR(std::fabs(e[i].mean()), bias, 5.0 * sigma / std::sqrt(kN));
  }
}

TEST(Sensors, AhrsTiltBiasNoiseAndYawDrift) {
  NodeOptions o;
  o.sensors.ahrs.tilt_bias_deg = 2.0;
  Rig rig(o);
  for (int k = 0; k < 10; ++k) {
    Sample s = rig.sync();
    const auto r = rel(s.quat.q_WI, s.truth.quat_WT);
    // From the vector part (w near 1 carries the small angle badly at the frame's 2^-14).
    const double ang = 2.0 * std::asin(std::sqrt(r[1] * r[1] + r[2] * r[2] + r[3] * r[3])) / kDegRad;
    EXPECT_NEAR(ang, 2.0, 0.01);
    EXPECT_NEAR(r[3], 0.0, 2e-4);  // about a horizontal axis
    if (k == 0)
      std::printf("AHRS tilt bias: configured 2.000 deg, measured %.4f deg (axis z component %.1e)\n", ang,
                  r[3]);
  }
  NodeOptions n;
  n.sensors.ahrs.tilt_noise_deg = 0.5;
  Rig rn(n);
  std::array<Stats, 2> e;
  for (int k = 0; k < kN; ++k) {
    Sample s = rn.sync();
    const auto r = rel(s.quat.q_WI, s.truth.quat_WT);
    for (int i = 0; i < 2; ++i) e[i].add(2.0 * r[1 + i] / kDegRad);
  }
  std::printf("AHRS tilt noise: configured 0.500 deg, measured x %.3f y %.3f deg\n", e[0].sd(), e[1].sd());
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(e[i].sd(), 0.5, 0.05);
  NodeOptions y;
  y.sensors.ahrs.yaw_drift_deg_per_min = 60.0;  // 1 deg/s
  Rig ry(y);
  Sample s;
  for (int k = 0; k < 400; ++k) s = ry.sync();  // 1 s of samples
  const auto r = rel(s.quat.q_WI, s.truth.quat_WT);
  const double yaw = 2.0 * std::atan2(r[3], r[0]) / kDegRad;
  std::printf("AHRS yaw drift: configured 1.000 deg after 1 s, measured %.4f deg\n", yaw);
  EXPECT_NEAR(yaw, 1.0, 0.01);
  const double norm = std::sqrt(s.quat.q_WI[0] * s.quat.q_WI[0] + s.quat.q_WI[1] * s.quat.q_WI[1] +
                                s.quat.q_WI[2] * s.quat.q_WI[2] + s.quat.q_WI[3] * s.quat.q_WI[3]);
  EXPECT_NEAR(norm, 1.0, 3e-4);  // unit, to the frame's 2^-14
}

TEST(Sensors, FootForceNoiseOffsetAndScale) {
  NodeOptions o;
  o.sensors.foot_ft.force_noise_N = 5.0;
  o.sensors.foot_ft.moment_noise_Nm = 1.0;
  Rig rig(o);
  std::array<Stats, 3> ef, em;
  for (int k = 0; k < kN; ++k) {
    Sample s = rig.sync();
    for (int i = 0; i < 3; ++i) {
      ef[i].add(s.force[0].f_N[i] - s.truth.foot[0].f_W_N[i]);
      em[i].add(s.moment[1].tau_Nm[i] - s.truth.foot[1].tau_W_Nm[i]);
    }
  }
  for (int i = 0; i < 3; ++i) {
    std::printf(
        "foot force axis %d: sigma configured 5.000 N measured %.3f; moment sigma configured 1.000 N m "
        "measured %.3f\n",
        i, ef[i].sd(), em[i].sd());
    EXPECT_NEAR(ef[i].sd(), 5.0, 0.5);
    EXPECT_NEAR(em[i].sd(), 1.0, 0.1);
  }
  NodeOptions f;
  f.sensors.foot_ft.force_offset_max_N = 20.0;
  f.sensors.foot_ft.scale_error_max = 0.1;
  Rig rf(f);
  Sample a = rf.sync(), b = rf.sync();
  // Constant: the same truth reads the same; offset in +/-20 N; gain in 1 +/- 0.1 (fz ~ 390 N).
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.force[0].f_N[i], b.force[0].f_N[i]);
  const double fz = a.truth.foot[0].f_W_N[2];
  ASSERT_GT(fz, 300.0);
  const double ratio = a.force[0].f_N[2] / fz;
  std::printf("foot force: fz true %.1f N reported %.1f N (gain and offset within 1 +/- 0.1, +/- 20 N)\n", fz,
              a.force[0].f_N[2]);
  EXPECT_GT(ratio, 0.9 - 20.0 / fz);
  EXPECT_LT(ratio, 1.1 + 20.0 / fz);
  EXPECT_GT(std::fabs(a.force[0].f_N[2] - fz), 0.1);
  NodeOptions off;
  off.sensors.foot_ft.force_offset_max_N = 20.0;
  Rig ro(off);
  Sample c = ro.sync();
  for (int i = 0; i < 3; ++i) {
    const double d = c.force[1].f_N[i] - c.truth.foot[1].f_W_N[i];
    std::printf("foot force offset axis %d: %.2f N (configured uniform in +/- 20 N)\n", i, d);
    EXPECT_LE(std::fabs(d), 20.05);
  }
}

TEST(Sensors, LatencyInWholePeriods) {
  NodeOptions o;
  o.sensors.latency_periods = 3;
  Rig rig(o);
  std::vector<Sample> s;
  for (int k = 0; k < 60; ++k) s.push_back(rig.sync(true));  // the robot falls: q changes every period
  int checked = 0;
  for (int k = 10; k < 60; ++k) {
    for (int L = 0; L <= 5; ++L) {
      const double d = std::fabs(s[k].joint.at(3).q_rad - true_q(s[k - L].truth, 3));
      if (L == 3) {
        EXPECT_LT(d, 1e-4) << k;
      } else if (std::fabs(true_q(s[k - L].truth, 3) - true_q(s[k - 3].truth, 3)) > 5e-4) {
        EXPECT_GT(d, 1e-4) << k << " " << L;
      }
    }
    EXPECT_NEAR(s[k].force[0].f_N[2], s[k - 3].truth.foot[0].f_W_N[2], 0.06);
    ++checked;
  }
  std::printf(
      "latency: configured 3 periods; q and foot force match the truth 3 SYNCs earlier (%d samples)\n",
      checked);
}

TEST(Sensors, DifferentiatedVelocityNoiseAndLag) {
  // Noise: white encoder noise sigma through the difference and the low-pass:
  // sd = sigma / dt * alpha * sqrt(2 / (2 - alpha)).
  NodeOptions o;
  o.sensors.encoder.noise_rad = 1e-4;
  o.sensors.joint_velocity.differentiated = true;
  o.sensors.joint_velocity.drive_rate_hz = 2000.0;
  o.sensors.joint_velocity.lowpass_hz = 100.0;
  const double dt = 0.5e-3, alpha = 1.0 - std::exp(-2.0 * M_PI * 100.0 * dt);
  const double expect = 1e-4 / dt * alpha * std::sqrt(2.0 / (2.0 - alpha));
  // The drives hold no torque: the robot falls the same way in a twin without encoder
  // noise, and the filter is linear, so the difference of the two reports is the noise
  // alone (the lag's own error cancels). Each leg joint's drive has its own stream.
  Stats e;
  NodeOptions clean = o;
  clean.sensors.encoder.noise_rad = 0.0;
  Rig rig(o), twin(clean);
  for (int k = 0; k < 200; ++k) {
    const Sample a = rig.sync(true), b = twin.sync(true);
    if (k >= 5)
      for (int j = 0; j < cm::kNumLegJoints; ++j) e.add(a.joint.at(j).qd_radps - b.joint.at(j).qd_radps);
  }
  std::printf("differentiated velocity noise: expected %.4f rad/s measured %.4f (%zu samples)\n", expect,
              e.sd(), e.v.size());
  EXPECT_NEAR(e.sd(), expect, 0.1 * expect);

  // The realistic 16-bit encoder (2 pi/65536, noise 5e-5 rad, dithering the quantisation:
  // its error about white with variance res^2/12) through the same difference and filter.
  {
    NodeOptions r = o, exact = o;
    r.sensors.encoder.resolution_rad = 2.0 * M_PI / 65536.0;
    r.sensors.encoder.noise_rad = 5e-5;
    exact.sensors.encoder.noise_rad = 0.0;
    const double sig = std::sqrt(5e-5 * 5e-5 + std::pow(2.0 * M_PI / 65536.0, 2) / 12.0);
    const double want = sig / dt * alpha * std::sqrt(2.0 / (2.0 - alpha));
    Stats q;
    Rig ra(r), rb(exact);
    for (int k = 0; k < 200; ++k) {
      const Sample a = ra.sync(true), b = rb.sync(true);
      if (k >= 5)
        for (int j = 0; j < cm::kNumLegJoints; ++j) q.add(a.joint.at(j).qd_radps - b.joint.at(j).qd_radps);
    }
    std::printf(
        "16-bit encoder differentiated at 2 kHz, 100 Hz low-pass: velocity noise expected %.4f rad/s "
        "measured "
        "%.4f (%zu samples)\n",
        want, q.sd(), q.v.size());
    EXPECT_NEAR(q.sd(), want, 0.1 * want);
  }

  // Lag: exact encoder; reported(t) ~ true(t - lag), lag = (1 - alpha)/alpha dt, the filter's
  // low-frequency delay (the world's semi-explicit Euler, q += h u_new, makes the backward
  // difference over one step exactly the velocity at the step's end: no half-step).
  NodeOptions x;
  x.sensors.joint_velocity.differentiated = true;
  x.sensors.joint_velocity.lowpass_hz = 100.0;
  Rig rx(x);
  std::vector<Sample> t;
  for (int k = 0; k < 200; ++k) t.push_back(rx.sync(true));
  const double lag_expect = (1.0 - alpha) / alpha * dt;
  double num = 0, den = 0;
  for (int k = 20; k < 150; ++k) {
    const double qdd = (true_qd(t[k + 1].truth, 3) - true_qd(t[k - 1].truth, 3)) / (2 * kPeriod);
    const double err = t[k].joint.at(3).qd_radps - true_qd(t[k].truth, 3);
    num += -err * qdd;
    den += qdd * qdd;
  }
  const double lag = num / den;
  std::printf("differentiated velocity lag: expected %.3f ms measured %.3f ms\n", lag_expect * 1e3,
              lag * 1e3);
  EXPECT_NEAR(lag, lag_expect, 0.1 * lag_expect);
}

// Fits y(t) = x (1 - exp(-(t - t0) / tau)) on the reported torques of joint 0: tau from
// the slope of ln(1 - y/x) over the samples between 5 % and 95 %.
double fit_tau(const std::vector<double>& y, double x) {
  double st = 0, sl = 0, stt = 0, stl = 0;
  int n = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double r = y[k] / x;
    if (r < 0.05 || r > 0.95) continue;
    const double t = double(k) * kPeriod, l = std::log(1.0 - r);
    st += t, sl += l, stt += t * t, stl += t * l;
    ++n;
  }
  const double slope = (n * stl - st * sl) / (n * stt - st * st);
  return -1.0 / slope;
}

std::vector<double> step_response(const NodeOptions& o, double tau_Nm, int periods, int joint = 0) {
  Rig rig(o);
  rig.enable();
  std::vector<double> y;
  for (int k = 0; k < periods; ++k) {
    for (int j = 0; j < kNumJoints; ++j) rig.command(j, JointControl::kTorque, j == joint ? tau_Nm : 0.0);
    Sample s = rig.sync(true);
    y.push_back(s.joint.at(joint).tau_Nm);
  }
  // y[k] is reported at SYNC k: the torque applied over the last step of the period before.
  return y;
}

TEST(Servo, FirstOrderBandwidthFromTheStepResponse) {
  for (double bw : {10.0, 25.0}) {
    NodeOptions o;
    o.actuators.servo_order = 1;
    o.actuators.bandwidth_hz = bw;
    const auto y = step_response(o, 100.0, 80);
    const double tau = fit_tau(y, 100.0);
    // 63 % rise time, interpolated between the frames (from the latch, SYNC 0 of the step).
    double t63 = -1;
    for (std::size_t k = 1; k < y.size(); ++k)
      if (y[k] >= 63.2 && y[k - 1] < 63.2)
        t63 = (double(k - 1) + (63.2 - y[k - 1]) / (y[k] - y[k - 1])) * kPeriod;
    t63 -= 0.5e-3;  // frame k: the torque of the step that ended 0.5 ms before SYNC k
    std::printf(
        "servo order 1: configured %.1f Hz (tau %.2f ms); fitted tau %.2f ms = %.2f Hz; 63 %% rise time "
        "%.2f ms after the latch = %.2f Hz\n",
        bw, 1e3 / (2 * M_PI * bw), tau * 1e3, 1.0 / (2 * M_PI * tau), t63 * 1e3, 1.0 / (2 * M_PI * t63));
    EXPECT_NEAR(1.0 / (2 * M_PI * tau), bw, 0.03 * bw);
    EXPECT_NEAR(t63, 1.0 / (2 * M_PI * bw), 0.1 / (2 * M_PI * bw));
    EXPECT_NEAR(y.back(), 100.0, 0.05);
  }
}

TEST(Servo, ActuatorLagIsAFirstOrderServo) {
  // The scenario's actuator_lag_s = tau is servo_order 1 at bandwidth 1 / (2 pi tau).
  NodeOptions lag;
  lag.actuator_lag_s = 0.010;
  NodeOptions servo;
  servo.actuators.servo_order = 1;
  servo.actuators.bandwidth_hz = 1.0 / (2.0 * M_PI * 0.010);
  const double a = fit_tau(step_response(lag, 100.0, 60), 100.0),
               b = fit_tau(step_response(servo, 100.0, 60), 100.0);
  std::printf("actuator_lag_s 10 ms: fitted tau %.3f ms; servo order 1 at %.2f Hz: fitted tau %.3f ms\n",
              a * 1e3, servo.actuators.bandwidth_hz, b * 1e3);
  EXPECT_NEAR(a, 0.010, 3e-4);
  EXPECT_NEAR(b, 0.010, 3e-4);
}

TEST(Servo, SecondOrderOvershootAndPeakTime) {
  NodeOptions o;
  o.actuators.servo_order = 2;
  o.actuators.bandwidth_hz = 10.0;
  o.actuators.damping = 0.5;
  const auto y = step_response(o, 100.0, 120);
  const double peak = *std::max_element(y.begin(), y.end());
  const std::size_t kp = std::max_element(y.begin(), y.end()) - y.begin();
  const double wn = 2 * M_PI * 10.0, z = 0.5;
  const double os = 100.0 * std::exp(-z * M_PI / std::sqrt(1 - z * z)),
               tp = M_PI / (wn * std::sqrt(1 - z * z));
  // Frame k reports the torque of the step that ended 0.5 ms before SYNC k (k periods after the latch).
  const double t_peak = double(kp) * kPeriod - 0.5e-3;
  std::printf(
      "servo order 2 (10 Hz, damping 0.5): overshoot expected %.2f %% measured %.2f %%; peak time expected "
      "%.1f ms measured %.1f ms (2.5 ms frames)\n",
      os, peak - 100.0, tp * 1e3, t_peak * 1e3);
  EXPECT_NEAR(peak - 100.0, os, 0.6);
  EXPECT_NEAR(t_peak, tp, 0.5 * kPeriod + 1e-4);
  EXPECT_NEAR(y.back(), 100.0, 0.3);
}

TEST(Servo, TransportDelayAndTorqueNoise) {
  NodeOptions ideal;
  const auto a = step_response(ideal, 50.0, 10);
  NodeOptions d;
  d.actuators.transport_delay_periods = 2;
  const auto b = step_response(d, 50.0, 10);
  auto first = [](const std::vector<double>& y) {
    for (std::size_t k = 0; k < y.size(); ++k)
      if (y[k] > 1.0) return int(k);
    return -1;
  };
  std::printf("transport delay: configured 2 periods, measured %d periods\n", first(b) - first(a));
  EXPECT_EQ(first(b) - first(a), 2);
  NodeOptions n;
  n.actuators.torque_noise_Nm = 3.0;
  const auto y = step_response(n, 0.0, kN / 2);
  Stats e;
  for (std::size_t k = 5; k < y.size(); ++k) e.add(y[k]);
  std::printf("torque noise: configured 3.000 N m measured %.3f (%zu samples)\n", e.sd(), e.v.size());
  EXPECT_NEAR(e.sd(), 3.0, 0.3);
}

TEST(Sensors, IdealOptionsReportTheTruthExactly) {
  // With every field at its default the frames carry the truth (to their LSB), as before.
  Rig rig(NodeOptions{});
  for (int k = 0; k < 20; ++k) {
    Sample s = rig.sync(true);
    EXPECT_NEAR(s.joint.at(3).q_rad, true_q(s.truth, 3), 0.51e-4);
    EXPECT_NEAR(s.joint.at(3).qd_radps, true_qd(s.truth, 3), 0.51e-3);
    EXPECT_NEAR(s.force[0].f_N[2], s.truth.foot[0].f_W_N[2], 0.051);
  }
}

TEST(Sensors, RealisticProfileSigmasFromTheFrames) {
  // The realistic profile's white noises, measured at its own values (the frames' LSBs
  // add LSB^2/12 of variance: 1.3 % on the gyro, 4 % on the accelerometer).
  Plant p;
  std::string err;
  ASSERT_TRUE(load_plant("realistic", p, &err)) << err;
  NodeOptions o;
  o.sensors = p.sensors;
  o.actuators = p.actuators;
  o.seed = 5;
  Rig rig(o);
  rig.enable();
  Stats gyro, accel, tilt, tilt_y, force, moment, torque;
  for (int k = 0; k < kN; ++k) {
    for (int j = 0; j < kNumJoints; ++j) rig.command(j, JointControl::kTorque, 0.0);
    Sample s = rig.sync();  // the world stands still: only the sensors move
    gyro.add(s.gyro.w_I_radps[0] - s.truth.omega_T_radps[0]);
    accel.add(s.accel.f_I_mps2[1] - s.truth.f_T_imu_mps2[1]);
    const auto r = rel(s.quat.q_WI, s.truth.quat_WT);
    tilt.add(2.0 * r[1] / kDegRad);
    tilt_y.add(2.0 * r[2] / kDegRad);
    force.add(s.force[0].f_N[0] - s.truth.foot[0].f_W_N[0]);
    moment.add(s.moment[0].tau_Nm[1] - s.truth.foot[0].tau_W_Nm[1]);
  }
  {  // the drives need the world to step: their own run (the robot falls; the torque is still measured)
    NodeOptions d;
    d.actuators = p.actuators;
    d.seed = 5;
    const auto y = step_response(d, 0.0, kN / 2);
    for (std::size_t k = 10; k < y.size(); ++k) torque.add(y[k]);
  }
  const double g_sigma = 0.005 * 20.0, a_sigma = 25e-6 * 9.80665 * 20.0;
  std::printf(
      "realistic: gyro sigma configured %.4f deg/s measured %.4f; accel sigma configured %.5f m/s2 measured "
      "%.5f; tilt noise configured 0.100 deg measured %.4f; foot force sigma configured 2.000 N measured "
      "%.3f; "
      "moment sigma configured 0.200 N m measured %.4f; torque noise configured 1.000 N m measured %.3f "
      "(%d samples each, torque %zu)\n",
      g_sigma, gyro.sd() / kDegRad, a_sigma, accel.sd(), tilt.sd(), force.sd(), moment.sd(), torque.sd(), kN,
      torque.v.size());
  EXPECT_NEAR(gyro.sd() / kDegRad, g_sigma, 0.1 * g_sigma);
  EXPECT_NEAR(accel.sd(), a_sigma, 0.1 * a_sigma);
  EXPECT_NEAR(tilt.sd(), 0.1, 0.01);
  EXPECT_NEAR(force.sd(), 2.0, 0.2);
  EXPECT_NEAR(moment.sd(), 0.2, 0.02);
  EXPECT_NEAR(torque.sd(), 1.0, 0.1);
  const double tilt_bias = std::hypot(tilt.mean(), tilt_y.mean());
  std::printf("realistic: gyro bias x %.4f deg/s (configured +/-0.05), tilt bias %.4f deg (configured 0.5)\n",
              gyro.mean() / kDegRad, tilt_bias);
  EXPECT_NEAR(tilt_bias, 0.5, 0.01);
  EXPECT_NEAR(std::fabs(gyro.mean() / kDegRad), 0.05, 5.0 * g_sigma / std::sqrt(kN));
}

// ---- the CAN layer (FaultyBus): CRC errors are retransmissions, lost after the retry limit ----

TEST(CanLayer, CrcErrorsDelayByRetransmissionsAndLoseAfterTheLimit) {
  InProcessHub hub("c", 65536, false);
  auto a = hub.attach("a"), b = hub.attach("b");
  double now = 0.0;
  FaultyBus fb(
      *a, [&] { return now; }, 42);
  fb.set_can_layer(CanLayer{2, 150e-6});
  BusFaults f;
  f.corrupt_rate = 0.5;
  fb.set_faults(f);
  const int n = 8000;
  std::array<int, 4> at{};  // delivered after 0, 1, 2 retries; [3] lost
  std::array<CanFrame, 64> buf;
  for (int i = 0; i < n; ++i) {
    now = i * 0.01;
    CanFrame fr;
    fr.id = 0x181;
    fr.len = 8;
    fr.data[0] = static_cast<std::uint8_t>(i);
    ASSERT_EQ(fb.write(std::span<const CanFrame>(&fr, 1)).count, 1u);
    int got = -1;
    for (int k = 0; k <= 2 && got < 0; ++k) {
      now = i * 0.01 + k * 150e-6 + 1e-9;
      (void)fb.read(buf);  // releases the held transmissions that are due
      if (b->read(buf).count == 1) {
        got = k;
        EXPECT_EQ(buf[0].data[0], static_cast<std::uint8_t>(i));  // late, not wrong
      }
    }
    ++at[got < 0 ? 3 : got];
  }
  const BusCounters c = fb.counters();
  std::printf(
      "CRC errors p = 0.5, retry limit 2, %d frames: delivered at once %.4f (0.5), after 1 retry %.4f "
      "(0.25), "
      "after 2 %.4f (0.125), lost %.4f (p^3 = 0.125); error frames %llu\n",
      n, at[0] / double(n), at[1] / double(n), at[2] / double(n), at[3] / double(n),
      static_cast<unsigned long long>(c.error_frames));
  EXPECT_NEAR(at[0] / double(n), 0.5, 0.05);
  EXPECT_NEAR(at[1] / double(n), 0.25, 0.025);
  EXPECT_NEAR(at[2] / double(n), 0.125, 0.0125);
  EXPECT_NEAR(at[3] / double(n), 0.125, 0.0125);
  EXPECT_EQ(c.lost, static_cast<std::uint64_t>(at[3]));
  EXPECT_EQ(c.rx_corrupted, 0u);  // nothing delivered corrupted
  EXPECT_EQ(c.error_frames, static_cast<std::uint64_t>(at[1] + 2 * at[2] + 3 * at[3]));
}

TEST(CanLayer, UndetectedCorruptionAtItsOwnRate) {
  InProcessHub hub("u", 65536, false);
  auto a = hub.attach("a"), b = hub.attach("b");
  double now = 0.0;
  FaultyBus fb(
      *b, [&] { return now; }, 7);
  BusFaults f;
  f.undetected_rate = 0.05;
  fb.set_faults(f);
  const int n = 20000;
  int bad = 0, got = 0;
  std::array<CanFrame, 64> buf;
  for (int i = 0; i < n; ++i) {
    CanFrame fr;
    fr.id = 0x201;
    fr.len = 8;
    ASSERT_EQ(a->write(std::span<const CanFrame>(&fr, 1)).count, 1u);  // received through the FaultyBus
    const IoResult r = fb.read(buf);
    for (std::uint32_t k = 0; k < r.count; ++k) {
      ++got;
      int ones = 0;
      for (int d = 0; d < 8; ++d) ones += __builtin_popcount(buf[k].data[d]);
      bad += ones > 0;
      EXPECT_LE(ones, 1);
    }
  }
  std::printf("undetected corruption: configured 0.0500, measured %.4f (%d frames, all delivered)\n",
              bad / double(n), n);
  EXPECT_EQ(got, n);
  EXPECT_NEAR(bad / double(n), 0.05, 0.005);
  EXPECT_EQ(fb.counters().rx_corrupted, static_cast<std::uint64_t>(bad));
}

}  // namespace
}  // namespace stride::simhost
