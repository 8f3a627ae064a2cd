// Configuration file loader: nlohmann-json parse, a position index for error
// lines, then a strict schema walk (unknown keys are refused: a typo in a gain
// name must not silently fall back to a default).
#include "stride/firmware/config.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "stride/drivers/json_position.h"

namespace stride::firmware {

using nlohmann::json;
namespace sv = stride::core::supervisor;

std::string ConfigError::message() const {
  std::ostringstream s;
  s << file;
  if (line > 0) s << ':' << line << ':' << column;
  s << ": ";
  if (!path.empty()) s << path << ": ";
  s << reason;
  return s.str();
}

void line_column(const std::string& text, std::size_t byte_offset, int& line, int& column) {
  stride::json_position::lineColumn(text, byte_offset, line, column);
}

const char* walk_planner_name(WalkPlanner p) noexcept { return p == WalkPlanner::kDcm ? "dcm" : "ics"; }

namespace {

// ---- the schema walk ---------------------------------------------------------
struct Fail {
  std::string path;
  std::string reason;
};

std::string type_name(const json& j) { return j.type_name(); }

/// One JSON object being read: remembers which keys were used, refuses the rest.
class Obj {
 public:
  Obj(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw Fail{path_, "expected an object, got " + type_name(j_)};
  }
  ~Obj() = default;
  Obj(const Obj&) = delete;
  Obj& operator=(const Obj&) = delete;

  bool has(const std::string& k) const { return j_.contains(k); }
  std::string path(const std::string& k) const { return path_ + "/" + k; }
  const json& at(const std::string& k) {
    used_.insert(k);
    if (!j_.contains(k)) throw Fail{path(k), "missing required key"};
    return j_.at(k);
  }
  double num(const std::string& k, double lo, double hi) {
    const json& v = at(k);
    if (!v.is_number()) throw Fail{path(k), "expected a number, got " + type_name(v)};
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi) {
      std::ostringstream s;
      s << "value " << x << " is outside [" << lo << ", " << hi << "]";
      throw Fail{path(k), s.str()};
    }
    return x;
  }
  double num(const std::string& k, double lo, double hi, double dflt) {
    if (!has(k)) return dflt;
    return num(k, lo, hi);
  }
  long integer(const std::string& k, long lo, long hi) {
    const json& v = at(k);
    if (!v.is_number_integer()) throw Fail{path(k), "expected an integer, got " + type_name(v)};
    const long x = v.get<long>();
    if (x < lo || x > hi) throw Fail{path(k), "value " + std::to_string(x) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"};
    return x;
  }
  long integer(const std::string& k, long lo, long hi, long dflt) {
    if (!has(k)) return dflt;
    return integer(k, lo, hi);
  }
  bool boolean(const std::string& k, bool dflt) {
    if (!has(k)) return dflt;
    const json& v = at(k);
    if (!v.is_boolean()) throw Fail{path(k), "expected true or false, got " + type_name(v)};
    return v.get<bool>();
  }
  std::string str(const std::string& k) {
    const json& v = at(k);
    if (!v.is_string()) throw Fail{path(k), "expected a string, got " + type_name(v)};
    return v.get<std::string>();
  }
  std::string str(const std::string& k, const std::string& dflt) {
    if (!has(k)) return dflt;
    return str(k);
  }
  /// Refuses keys that were never read.
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!used_.count(it.key()) && it.key().rfind("_comment", 0) != 0 && it.key() != "$comment")
        throw Fail{path(it.key()), "unknown key"};
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
};

int joint_index(const std::string& name, const std::string& path) {
  for (int j = 0; j < kNumJoints; ++j)
    if (name == kJointNames[j]) return j;
  std::string all;
  for (const char* n : kJointNames) all += std::string(all.empty() ? "" : ", ") + n;
  throw Fail{path, "unknown joint \"" + name + "\" (one of: " + all + ")"};
}

void read_joint(const json& j, const std::string& path, JointConfig& jc, const std::string& name) {
  Obj o(j, path);
  jc.offset_rad = o.num("offset_rad", -M_PI, M_PI, 0.0);
  jc.sign = o.num("sign", -1.0, 1.0, 1.0);
  if (jc.sign != 1.0 && jc.sign != -1.0) throw Fail{o.path("sign"), "must be +1 or -1"};
  jc.limits.q_min_rad = o.num("q_min_rad", -2 * M_PI, 2 * M_PI);
  jc.limits.q_max_rad = o.num("q_max_rad", -2 * M_PI, 2 * M_PI);
  if (!(jc.limits.q_min_rad < jc.limits.q_max_rad))
    throw Fail{o.path("q_max_rad"), "q_max_rad must be greater than q_min_rad for " + name};
  jc.limits.qd_max_radps = o.num("qd_max_radps", 0.01, 1000.0);
  jc.limits.tau_max_Nm = o.num("tau_max_Nm", 0.01, 1.0e4);
  jc.tau_cmd_max_Nm = o.num("tau_cmd_max_Nm", 0.0, jc.limits.tau_max_Nm, jc.limits.tau_max_Nm);
  jc.stand_kp_Nm_per_rad = o.num("stand_kp_Nm_per_rad", 0.0, 1.0e5, 0.0);
  jc.stand_kd_Nms_per_rad = o.num("stand_kd_Nms_per_rad", 0.0, 1.0e4, 0.0);
  jc.safe_kd_Nms_per_rad = o.num("safe_kd_Nms_per_rad", 0.0, 1.0e4, 0.0);
  o.done();
}

// ---- walk mode's step planner ("walk.planner", "walk.dcm") -------------------
void read_dcm(const json& j, stride::core::dcm::DcmConfig& d) {
  Obj o(j, "/walk/dcm");
  const auto rd = [&o](const char* key, double lo, double hi, double& field) { field = o.num(key, lo, hi, field); };
  rd("gravity_mps2", 1.0, 20.0, d.gravity_mps2);
  rd("lipm_height_m", 0.3, 2.0, d.lipm_height_m);
  rd("mass_kg", 1.0, 500.0, d.mass_kg);
  rd("step_time_nominal_s", 0.05, 2.0, d.step_time_nominal_s);
  rd("step_time_min_s", 0.05, 2.0, d.step_time_min_s);
  rd("step_time_max_s", 0.05, 2.0, d.step_time_max_s);
  rd("double_support_s", 0.0, 2.0, d.double_support_s);
  rd("double_support_min_s", 0.0, 2.0, d.double_support_min_s);
  rd("double_support_max_s", 0.0, 2.0, d.double_support_max_s);
  rd("double_support_dcm_tolerance_m", 0.0, 1.0, d.double_support_dcm_tolerance_m);
  rd("step_width_nominal_m", 0.0, 1.0, d.step_width_nominal_m);
  rd("step_length_min_m", -1.5, 1.5, d.step_length_min_m);
  rd("step_length_max_m", -1.5, 1.5, d.step_length_max_m);
  rd("step_width_min_m", -0.5, 1.0, d.step_width_min_m);
  rd("step_width_max_m", -0.5, 1.0, d.step_width_max_m);
  rd("weight_step_x", 1e-9, 1e9, d.weight_step_x);
  rd("weight_step_y", 1e-9, 1e9, d.weight_step_y);
  rd("weight_tau", 1e-9, 1e9, d.weight_tau);
  rd("weight_offset_x", 1e-9, 1e9, d.weight_offset_x);
  rd("weight_offset_y", 1e-9, 1e9, d.weight_offset_y);
  rd("dcm_gain_1ps", 0.0, 100.0, d.dcm_gain_1ps);
  rd("cop_half_length_m", 0.0, 0.5, d.cop_half_length_m);
  rd("cop_half_width_m", 0.0, 0.5, d.cop_half_width_m);
  rd("swing_height_m", 0.001, 0.5, d.swing_height_m);
  rd("swing_apex_fraction", 0.05, 0.95, d.swing_apex_fraction);
  rd("swing_min_horizon_s", 0.001, 0.5, d.swing_min_horizon_s);
  rd("swing_max_accel_mps2", 0.1, 1000.0, d.swing_max_accel_mps2);
  rd("swing_terminal_s", 0.0, 0.5, d.swing_terminal_s);
  rd("transition_threshold_s", 0.0, 0.1, d.transition_threshold_s);
  rd("control_period_s", 0.0001, 0.1, d.control_period_s);
  d.qp_max_iterations = static_cast<int>(o.integer("qp_max_iterations", 1, 1000, d.qp_max_iterations));
  o.done();
  if (!(d.step_time_min_s <= d.step_time_nominal_s && d.step_time_nominal_s <= d.step_time_max_s))
    throw Fail{"/walk/dcm/step_time_nominal_s", "must lie in [step_time_min_s, step_time_max_s]"};
  if (!(d.double_support_min_s <= d.double_support_s && d.double_support_s <= d.double_support_max_s))
    throw Fail{"/walk/dcm/double_support_s", "must lie in [double_support_min_s, double_support_max_s]"};
  if (!(d.step_length_min_m <= d.step_length_max_m))
    throw Fail{"/walk/dcm/step_length_max_m", "must not be less than step_length_min_m"};
  if (!(d.step_width_min_m <= d.step_width_max_m))
    throw Fail{"/walk/dcm/step_width_max_m", "must not be less than step_width_min_m"};
  stride::core::dcm::DcmPlanner check;
  if (check.configure(d) != stride::core::Status::kOk) throw Fail{"/walk/dcm", "refused by the DCM planner"};
}

void read_walk_planner(Obj& w, WalkConfig& k) {
  const std::string p = w.str("planner", walk_planner_name(k.planner));
  if (p == "ics") {
    k.planner = WalkPlanner::kIcs;
  } else if (p == "dcm") {
    k.planner = WalkPlanner::kDcm;
  } else {
    throw Fail{"/walk/planner", "unknown planner \"" + p + "\" (one of: ics, dcm)"};
  }
  if (w.has("dcm")) read_dcm(w.at("dcm"), k.dcm);
}

FirmwareConfig walk(const json& root) {
  FirmwareConfig c;
  Obj o(root, "");
  const long version = o.integer("format_version", 1, 1);
  (void)version;
  c.period_ns = static_cast<std::int64_t>(std::llround(o.num("period_ms", 0.25, 20.0) * 1e6));
  c.v_des_mps = o.num("v_des_mps", -0.5, 1.5);
  c.v_des_min_mps = o.num("v_des_min_mps", -0.5, 1.5, 0.0);
  c.v_des_max_mps = o.num("v_des_max_mps", -0.5, 1.5, 1.2);
  if (!(c.v_des_min_mps <= c.v_des_mps && c.v_des_mps <= c.v_des_max_mps))
    throw Fail{"/v_des_mps", "must lie in [v_des_min_mps, v_des_max_mps]"};
  c.control_socket = o.str("control_socket", c.control_socket);
  c.auto_stand = o.boolean("auto_stand", true);

  if (o.has("walk")) {  // optional: the gait state machine's tunables
    Obj w(o.at("walk"), "/walk");
    WalkConfig& k = c.walk;
    k.min_double_support_s = w.num("min_double_support_s", 0.0, 1.0, k.min_double_support_s);
    k.min_swing_s = w.num("min_swing_s", 0.0, 1.0, k.min_swing_s);
    k.min_planned_swing_s = w.num("min_planned_swing_s", 0.0, 1.0, k.min_planned_swing_s);
    k.abort_unclear_swing = w.boolean("abort_unclear_swing", k.abort_unclear_swing);
    k.latch_touchdown_x_s = w.num("latch_touchdown_x_s", 0.0, 0.2, k.latch_touchdown_x_s);
    k.liftoff_knee_rad = w.num("liftoff_knee_rad", 0.0, 1.5, k.liftoff_knee_rad);
    k.max_step_ahead_of_com_m = w.num("max_step_ahead_of_com_m", 0.0, 2.0, k.max_step_ahead_of_com_m);
    k.attitude_priority = w.boolean("attitude_priority", k.attitude_priority);
    k.min_clearance_m = w.num("min_clearance_m", 0.0, 0.2, k.min_clearance_m);
    k.max_swing_s = w.num("max_swing_s", 0.1, 10.0, k.max_swing_s);
    k.max_double_support_s = w.num("max_double_support_s", 0.1, 10.0, k.max_double_support_s);
    k.seek_ground_mps2 = w.num("seek_ground_mps2", 0.0, 50.0, k.seek_ground_mps2);
    k.stop_speed_mps = w.num("stop_speed_mps", 0.0, 1.0, k.stop_speed_mps);
    k.v_des_ramp_mps2 = w.num("v_des_ramp_mps2", 0.0, 100.0, k.v_des_ramp_mps2);
    if (!(k.min_swing_s < k.max_swing_s)) throw Fail{"/walk/max_swing_s", "must be greater than min_swing_s"};
    read_walk_planner(w, k);
    w.done();
  }

  if (o.has("estimator")) {  // optional: the state estimator's options (core/estimation)
    Obj e(o.at("estimator"), "/estimator");
    EstimatorConfig& k = c.estimator;
    k.contact_on_N = e.num("contact_on_N", 1.0, 2000.0, k.contact_on_N);
    k.contact_off_N = e.num("contact_off_N", 0.0, 2000.0, k.contact_off_N);
    if (!(k.contact_off_N < k.contact_on_N)) throw Fail{"/estimator/contact_off_N", "must be less than contact_on_N"};
    k.debounce_contact = e.boolean("debounce_contact", k.debounce_contact);
    k.contact_on_impulse_Ns = e.num("contact_on_impulse_Ns", 0.0, 100.0, k.contact_on_impulse_Ns);
    k.contact_off_hold_s = e.num("contact_off_hold_s", 0.0, 0.5, k.contact_off_hold_s);
    k.filter_joint_vel = e.boolean("filter_joint_vel", k.filter_joint_vel);
    k.joint_pos_sigma_rad = e.num("joint_pos_sigma_rad", 1e-9, 0.1, k.joint_pos_sigma_rad);
    k.joint_vel_sigma_radps = e.num("joint_vel_sigma_radps", 1e-6, 10.0, k.joint_vel_sigma_radps);
    k.joint_acc_sigma_radps2 = e.num("joint_acc_sigma_radps2", 1e-3, 1e4, k.joint_acc_sigma_radps2);
    k.fuse_imu = e.boolean("fuse_imu", k.fuse_imu);
    k.acc_sigma_mps2 = e.num("acc_sigma_mps2", 1e-4, 100.0, k.acc_sigma_mps2);
    k.foot_pos_sigma_m = e.num("foot_pos_sigma_m", 1e-6, 1.0, k.foot_pos_sigma_m);
    k.foot_vel_sigma_mps = e.num("foot_vel_sigma_mps", 1e-6, 10.0, k.foot_vel_sigma_mps);
    k.contact_full_N = e.num("contact_full_N", 0.0, 5000.0, k.contact_full_N);
    if (!(k.contact_full_N > k.contact_off_N)) throw Fail{"/estimator/contact_full_N", "must be greater than contact_off_N"};
    k.slip_vel_mps = e.num("slip_vel_mps", 1e-3, 10.0, k.slip_vel_mps);
    if (e.has("p_T_imu_m")) {
      const json& v = e.at("p_T_imu_m");
      if (!v.is_array() || v.size() != 3) throw Fail{"/estimator/p_T_imu_m", "expected an array of 3 numbers (m)"};
      for (std::size_t i = 0; i < 3; ++i) {
        if (!v[i].is_number() || !std::isfinite(v[i].get<double>()) || std::abs(v[i].get<double>()) > 1.0)
          throw Fail{"/estimator/p_T_imu_m/" + std::to_string(i), "expected a number in [-1, 1]"};
        k.p_T_imu_m[i] = v[i].get<double>();
      }
    }
    k.estimate_tilt_bias = e.boolean("estimate_tilt_bias", k.estimate_tilt_bias);
    k.still_rate_radps = e.num("still_rate_radps", 1e-4, 10.0, k.still_rate_radps);
    k.still_acc_tol_mps2 = e.num("still_acc_tol_mps2", 1e-3, 10.0, k.still_acc_tol_mps2);
    k.still_min_s = e.num("still_min_s", 0.0, 60.0, k.still_min_s);
    k.tilt_bias_tau_s = e.num("tilt_bias_tau_s", 0.01, 600.0, k.tilt_bias_tau_s);
    k.tilt_bias_max_rad = e.num("tilt_bias_max_rad", 0.0, 0.5, k.tilt_bias_max_rad);
    e.done();
  }
  if (o.has("lowlevel")) {  // optional: the low level's swing-ankle hold (core/lowlevel)
    Obj l(o.at("lowlevel"), "/lowlevel");
    LowLevelConfig& k = c.lowlevel;
    k.swing_ankle_hold = l.boolean("swing_ankle_hold", k.swing_ankle_hold);
    k.swing_ankle_kp_Nm_per_rad = l.num("swing_ankle_kp_Nm_per_rad", 0.0, 1.0e4, k.swing_ankle_kp_Nm_per_rad);
    k.swing_ankle_kd_Nms_per_rad = l.num("swing_ankle_kd_Nms_per_rad", 0.0, 1.0e3, k.swing_ankle_kd_Nms_per_rad);
    k.swing_ankle_tau_max_Nm = l.num("swing_ankle_tau_max_Nm", 0.0, stride::core::model::kFootTorqueLimit_Nm,
                                     k.swing_ankle_tau_max_Nm);
    k.distribution.cop_margin = l.num("cop_margin", 0.05, 1.0, k.distribution.cop_margin);
    l.done();
  }

  {  // rt
    Obj r(o.at("rt"), "/rt");
    c.rt.priority = static_cast<int>(r.integer("priority", 1, 99));
    c.rt.cpu = static_cast<int>(r.integer("cpu", -1, 1023, -1));
    c.rt.lock_memory = r.boolean("lock_memory", true);
    c.rt.stack_prefault_bytes = static_cast<std::uint32_t>(r.integer("stack_prefault_kib", 0, 65536, 256) * 1024);
    c.rt.require_rt = r.boolean("require_rt", false);
    c.rt.warm_lead_us = static_cast<std::uint32_t>(r.integer("warm_lead_us", 0, 2000, 0));
    if (static_cast<std::int64_t>(c.rt.warm_lead_us) * 1000 >= c.period_ns / 2)
      throw Fail{"/rt/warm_lead_us", "must be shorter than half the period"};
    r.done();
  }
  {  // log
    Obj l(o.at("log"), "/log");
    c.log_path = l.str("path");
    c.log_ring_records = static_cast<std::uint32_t>(l.integer("ring_records", 64, 1 << 20, 4096));
    if (c.log_ring_records & (c.log_ring_records - 1)) throw Fail{"/log/ring_records", "must be a power of two"};
    l.done();
  }
  {  // buses
    const json& b = o.at("buses");
    if (!b.is_array() || b.empty()) throw Fail{"/buses", "expected a non-empty array of buses"};
    if (b.size() > static_cast<std::size_t>(kMaxBuses)) throw Fail{"/buses", "at most " + std::to_string(kMaxBuses) + " buses"};
    for (std::size_t i = 0; i < b.size(); ++i) {
      const std::string p = "/buses/" + std::to_string(i);
      Obj bo(b[i], p);
      BusConfig bc;
      bc.name = bo.str("name");
      if (bc.name.empty() || bc.name.size() > 15) throw Fail{p + "/name", "must be 1..15 characters (an interface name)"};
      for (const auto& other : c.buses)
        if (other.name == bc.name) throw Fail{p + "/name", "duplicate bus name \"" + bc.name + "\""};
      const std::string kind = bo.str("kind", "socketcan");
      if (kind == "socketcan") bc.kind = BusKind::kSocketCan;
      else if (kind == "virtual") bc.kind = BusKind::kVirtual;
      else if (kind == "inprocess") bc.kind = BusKind::kInProcess;
      else throw Fail{p + "/kind", "unknown bus kind \"" + kind + "\" (socketcan, virtual, inprocess)"};
      bc.bitrate_bps = static_cast<std::uint32_t>(bo.integer("bitrate_bps", 10'000, 8'000'000, 1'000'000));
      bc.fd = bo.boolean("fd", false);
      bo.done();
      c.buses.push_back(bc);
    }
  }
  std::array<std::int64_t, 3> hold_deadline_ns{};  // per node kind (drive, imu, foot), 0: the default deadline
  std::array<std::int64_t, 3> stop_deadline_ns{};  // per node kind: the controlled-stop bound, 0: none
  {  // supervisor
    Obj s(o.at("supervisor"), "/supervisor");
    const double deadline_ms = s.num("node_deadline_ms", 0.1, 1000.0);
    c.limits.max_consecutive_overruns = static_cast<std::uint32_t>(s.integer("max_consecutive_overruns", 1, 1000));
    c.limits.tau_cmd_trip_factor = s.num("tau_cmd_trip_factor", 1.0, 10.0, 1.5);
    c.limits.gyro_max_radps = s.num("gyro_max_radps", 0.1, 1000.0, 20.0);
    c.limits.acc_max_mps2 = s.num("acc_max_mps2", 1.0, 2000.0, 160.0);
    c.limits.quat_norm_tol = s.num("quat_norm_tol", 1e-6, 0.5, 0.05);
    c.limits.foot_force_min_N = s.num("foot_force_min_N", -1e4, 0.0, -100.0);
    c.limits.foot_force_max_N = s.num("foot_force_max_N", 1.0, 1e5, 3000.0);
    c.limits.tilt_max_rad = s.num("tilt_max_rad", 0.01, M_PI, 0.785);
    c.safe_stop_ramp_s = s.num("safe_stop_ramp_s", 0.0, 10.0, 0.5);
    c.preflight_s = s.num("preflight_s", 0.0, 10.0, 0.25);
    c.preflight_timeout_s = s.num("preflight_timeout_s", 0.1, 600.0, 5.0);
    c.limits.heartbeat_timeout_ns = static_cast<std::int64_t>(s.num("heartbeat_timeout_ms", 1.0, 10000.0, 250.0) * 1e6);
    c.limits.foot_force_step_max_N = s.num("foot_force_step_max_N", 1.0, 1e5, 765.2);
    c.limits.joint_jump_margin_rad = s.num("joint_jump_margin_rad", 0.0, 1.0, 0.01);
    c.drive_cmd_timeout_syncs = static_cast<int>(s.integer("drive_cmd_timeout_syncs", 1, 40, 8));
    // Per node kind, the cycles a lost, late or rejected sample is held before the node is stale:
    // the kind's data deadline becomes (hold + 1.5) periods (a sample held h cycles is (h + 1) periods old).
    if (s.has("hold_cycles")) {
      Obj h(s.at("hold_cycles"), "/supervisor/hold_cycles");
      for (int k = 0; k < 3; ++k) {
        static constexpr const char* kKinds[3] = {"drive", "imu", "foot"};
        const int cycles = static_cast<int>(h.integer(kKinds[k], 0, 400));
        hold_deadline_ns[k] = static_cast<std::int64_t>((cycles + 1.5) * static_cast<double>(c.period_ns));
      }
      h.done();
    }
    // Per node kind, the cycles (counted like hold_cycles) up to which a node past its hold
    // bound asks for a controlled stop into stand instead of a safe stop.
    if (s.has("stop_hold_cycles")) {
      Obj h(s.at("stop_hold_cycles"), "/supervisor/stop_hold_cycles");
      for (int k = 0; k < 3; ++k) {
        static constexpr const char* kKinds[3] = {"drive", "imu", "foot"};
        const int cycles = static_cast<int>(h.integer(kKinds[k], 0, 400));
        stop_deadline_ns[k] = static_cast<std::int64_t>((cycles + 1.5) * static_cast<double>(c.period_ns));
      }
      h.done();
    }
    c.limits.held_fraction_stop = s.num("held_fraction_stop", 0.0, 1.0, 0.0);
    s.done();
    // Nodes below may override the deadline.
    for (auto& d : c.limits.node_deadline_ns) d = static_cast<std::int64_t>(deadline_ms * 1e6);
  }
  {  // joints: an object keyed by joint name, every joint required
    Obj jo(o.at("joints"), "/joints");
    for (int j = 0; j < kNumJoints; ++j) read_joint(jo.at(kJointNames[j]), jo.path(kJointNames[j]), c.joints[j], kJointNames[j]);
    jo.done();
    for (int j = 0; j < kNumJoints; ++j) c.limits.joints[j] = c.joints[j].limits;
  }
  {  // nodes
    const json& n = o.at("nodes");
    if (!n.is_array() || n.empty()) throw Fail{"/nodes", "expected a non-empty array of nodes"};
    if (n.size() > static_cast<std::size_t>(kMaxNodes)) throw Fail{"/nodes", "at most " + std::to_string(kMaxNodes) + " nodes"};
    std::array<bool, kNumJoints> joint_seen{};
    std::array<bool, kNumFeet> foot_seen{};
    bool imu_seen = false;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string p = "/nodes/" + std::to_string(i);
      Obj no(n[i], p);
      NodeConfig nc;
      nc.name = no.str("name");
      const std::string kind = no.str("kind");
      nc.id = static_cast<std::uint8_t>(no.integer("id", 1, 127));
      const std::string bus = no.str("bus");
      bool found = false;
      for (std::size_t b = 0; b < c.buses.size(); ++b)
        if (c.buses[b].name == bus) { nc.bus = static_cast<std::uint8_t>(b); found = true; }
      if (!found) throw Fail{p + "/bus", "no bus named \"" + bus + "\" in /buses"};
      for (const auto& other : c.nodes)
        if (other.bus == nc.bus && other.id == nc.id)
          throw Fail{p + "/id", "node id " + std::to_string(nc.id) + " is already used on bus " + bus + " by \"" + other.name + "\""};
      if (kind == "joint") {
        nc.kind = NodeKind::kJoint;
        const int j = joint_index(no.str("joint"), p + "/joint");
        if (joint_seen[j]) throw Fail{p + "/joint", std::string("joint ") + kJointNames[j] + " has two nodes"};
        joint_seen[j] = true;
        nc.index = static_cast<std::uint8_t>(j);
      } else if (kind == "imu") {
        nc.kind = NodeKind::kImu;
        if (imu_seen) throw Fail{p + "/kind", "a second IMU node"};
        imu_seen = true;
      } else if (kind == "foot") {
        nc.kind = NodeKind::kFoot;
        const std::string side = no.str("side");
        if (side != "left" && side != "right") throw Fail{p + "/side", "must be \"left\" or \"right\""};
        nc.index = side == "left" ? 0 : 1;
        if (foot_seen[nc.index]) throw Fail{p + "/side", "a second " + side + " foot sensor"};
        foot_seen[nc.index] = true;
      } else {
        throw Fail{p + "/kind", "unknown node kind \"" + kind + "\" (joint, imu, foot)"};
      }
      const std::size_t k = c.nodes.size();
      const int kind_slot = nc.kind == NodeKind::kJoint ? 0 : (nc.kind == NodeKind::kImu ? 1 : 2);
      if (hold_deadline_ns[kind_slot] > 0) c.limits.node_deadline_ns[k] = hold_deadline_ns[kind_slot];
      if (no.has("deadline_ms")) c.limits.node_deadline_ns[k] = static_cast<std::int64_t>(no.num("deadline_ms", 0.1, 1000.0) * 1e6);
      nc.deadline_ns = c.limits.node_deadline_ns[k];
      c.limits.node_stop_deadline_ns[k] = stop_deadline_ns[kind_slot];
      no.done();
      c.nodes.push_back(nc);
    }
    for (int j = 0; j < kNumJoints; ++j)
      if (!joint_seen[j]) throw Fail{"/nodes", std::string("no node serves joint ") + kJointNames[j]};
    if (!imu_seen) throw Fail{"/nodes", "no IMU node"};
    for (int f = 0; f < kNumFeet; ++f)
      if (!foot_seen[f]) throw Fail{"/nodes", std::string("no ") + (f == 0 ? "left" : "right") + " foot sensor node"};
    c.limits.num_nodes = static_cast<int>(c.nodes.size());
    c.limits.num_buses = static_cast<int>(c.buses.size());
    for (std::size_t k = c.nodes.size(); k < static_cast<std::size_t>(kMaxNodes); ++k)
      c.limits.node_deadline_ns[k] = c.limits.node_stop_deadline_ns[k] = 0;
  }
  o.done();
  if (sv::validate(c.limits) != stride::core::Status::kOk) throw Fail{"/supervisor", "the supervisor limits are inconsistent"};
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    if (c.nodes[k].deadline_ns < c.period_ns)
      throw Fail{"/nodes/" + std::to_string(k) + "/deadline_ms", "deadline shorter than one control period"};
  }
  return c;
}

}  // namespace

ConfigResult parse_config(const std::string& text, const std::string& name) {
  ConfigResult r;
  r.error.file = name;
  json root;
  try {
    root = json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    // e.byte is the 1-based offset of the character where parsing failed.
    line_column(text, e.byte > 0 ? e.byte - 1 : 0, r.error.line, r.error.column);
    std::string what = e.what();
    // nlohmann: "[json.exception.parse_error.101] parse error at line 3, column 5: syntax error while parsing ..."
    const auto colon = what.find(": ");
    r.error.reason = colon != std::string::npos ? what.substr(colon + 2) : what;
    return r;
  }
  try {
    r.config = walk(root);
    r.config->source = name;
  } catch (const Fail& f) {
    const stride::json_position::PositionIndex index(text);
    line_column(text, index.offset(f.path), r.error.line, r.error.column);
    r.error.path = f.path.empty() ? "/" : f.path;
    r.error.reason = f.reason;
  } catch (const json::exception& e) {
    r.error.reason = e.what();
  }
  return r;
}

ConfigResult load_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigResult r;
    r.error.file = path;
    r.error.reason = "cannot open the file";
    return r;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

}  // namespace stride::firmware
