// The configuration loader: the default file loads and agrees with the CAN
// protocol's node ids and the drivers' default bus map; a bad file is refused
// naming the line (and column) and the reason; semantic errors name the key path.
#include "stride/firmware/config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/protocol.h"

namespace fw = stride::firmware;

namespace {

std::string default_text() {
  std::ifstream in(STRIDE_FW_DEFAULT_CONFIG);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The default file without its "lowlevel" section (a flat object), for tests that write their own.
std::string default_text_without_lowlevel() {
  std::string t = default_text();
  const auto b = t.find("\"lowlevel\": {");
  const auto e = b == std::string::npos ? b : t.find("},\n", b);
  EXPECT_NE(e, std::string::npos);
  if (e != std::string::npos) t.erase(b, e + 3 - b);
  return t;
}

// Replaces the first occurrence of `from` in the default file (or in `base`).
std::string edited(const std::string& from, const std::string& to, std::string t = default_text()) {
  const auto at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) t.replace(at, from.size(), to);
  return t;
}

// The default file with its nodes written out (as a robot wired otherwise would):
// each derived node as the explicit "nodes" entry that states the same.
nlohmann::json with_explicit_nodes() {
  auto j = nlohmann::json::parse(default_text());
  const auto r = fw::parse_config(default_text(), "default");
  EXPECT_TRUE(r.config) << r.error.message();
  if (!r.config) return j;
  j["nodes"] = nlohmann::json::array();
  for (const fw::NodeConfig& n : r.config->nodes) {
    nlohmann::json e = {{"name", n.name}, {"id", n.id}, {"bus", r.config->buses[n.bus].name}};
    if (n.kind == fw::NodeKind::kJoint) {
      e["kind"] = "joint";
      e["joint"] = fw::kJointNames[n.index];
    } else if (n.kind == fw::NodeKind::kImu) {
      e["kind"] = "imu";
    } else {
      e["kind"] = "foot";
      e["side"] = n.index == 0 ? "left" : "right";
    }
    j["nodes"].push_back(e);
  }
  return j;
}

int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  int line = 1, col = 1;
  fw::line_column(text, at, line, col);
  return line;
}

}  // namespace

TEST(FirmwareConfig, DefaultLoads) {
  const auto r = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
  ASSERT_TRUE(r.config) << r.error.message();
  const fw::FirmwareConfig& c = *r.config;
  EXPECT_EQ(c.period_ns, 2'500'000);
  EXPECT_EQ(c.nodes.size(), 15u);
  EXPECT_EQ(c.buses.size(), 4u);
  EXPECT_DOUBLE_EQ(c.v_des_mps, 0.56);
  EXPECT_EQ(c.limits.num_nodes, 15);
  // Per node kind, lost samples are held hold_cycles (8) periods: deadline (8 + 1.5) periods.
  EXPECT_EQ(c.limits.node_deadline_ns[0], 23'750'000);
  EXPECT_EQ(c.drive_cmd_timeout_syncs, 8);
  EXPECT_DOUBLE_EQ(c.limits.foot_force_step_max_N, 765.2);
  EXPECT_EQ(c.rt.priority, 80);
}

TEST(FirmwareConfig, DefaultAgreesWithProtocolAndBusMap) {
  const auto r = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
  ASSERT_TRUE(r.config);
  const auto map = stride::drivers::default_bus_map();
  ASSERT_EQ(static_cast<int>(r.config->buses.size()), map.num_buses);
  for (int b = 0; b < map.num_buses; ++b) {
    EXPECT_EQ(r.config->buses[b].name, std::string(map.buses[b].name.data()));
    EXPECT_EQ(r.config->buses[b].bitrate_bps, map.buses[b].bitrate_bps);
  }
  namespace proto = stride::drivers::proto;
  for (const fw::NodeConfig& n : r.config->nodes) {
    if (n.kind == fw::NodeKind::kJoint) {
      EXPECT_EQ(n.id, proto::joint_node(n.index)) << n.name;
    }
    if (n.kind == fw::NodeKind::kImu) {
      EXPECT_EQ(n.id, proto::kImuNode);
    }
    if (n.kind == fw::NodeKind::kFoot) {
      EXPECT_EQ(n.id, proto::foot_node(n.index));
    }
    EXPECT_EQ(map.bus_of(n.id), n.bus) << n.name;
  }
}

TEST(FirmwareConfig, SyntaxErrorNamesLineAndColumn) {
  // Drop the comma after "period_ms": 2.5 -> error at the next key's line.
  const std::string text = edited("\"period_ms\": 2.5,", "\"period_ms\": 2.5");
  const auto r = fw::parse_config(text, "bad.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.line, line_of(text, "\"v_des_mps\"")) << r.error.message();
  EXPECT_GT(r.error.column, 0);
  EXPECT_NE(r.error.reason.find("syntax error"), std::string::npos) << r.error.reason;
  EXPECT_EQ(r.error.message().rfind("bad.json:" + std::to_string(r.error.line) + ":", 0), 0u)
      << r.error.message();
}

// Two sections of one name are refused, not merged with the last one winning.
TEST(FirmwareConfig, DuplicateSectionIsRefused) {
  const std::string text = edited("\"period_ms\": 2.5,", "\"period_ms\": 2.5, \"period_ms\": 2.5,");
  const auto r = fw::parse_config(text, "dup.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.line, line_of(text, "\"period_ms\"")) << r.error.message();
  EXPECT_NE(r.error.reason.find("duplicate key \"period_ms\""), std::string::npos) << r.error.reason;
}

TEST(FirmwareConfig, TruncatedFile) {
  const std::string t = default_text().substr(0, 200);
  const auto r = fw::parse_config(t, "cut.json");
  ASSERT_FALSE(r.config);
  EXPECT_GT(r.error.line, 1);
}

TEST(FirmwareConfig, OutOfRangeNamesKeyPathAndLine) {
  const std::string text = edited("\"priority\": 80", "\"priority\": 150");
  const auto r = fw::parse_config(text, "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/rt/priority");
  EXPECT_EQ(r.error.line, line_of(text, "\"priority\": 150"));
  EXPECT_NE(r.error.reason.find("value 150 out of range [1, 99]"), std::string::npos) << r.error.reason;
}

TEST(FirmwareConfig, WarmLeadMustBeShorterThanHalfThePeriod) {
  const auto ok =
      fw::parse_config(edited("\"priority\": 80", "\"priority\": 80, \"warm_lead_us\": 200"), "f.json");
  ASSERT_TRUE(ok.config) << ok.error.message();
  EXPECT_EQ(ok.config->rt.warm_lead_us, 200u);
  const auto r =
      fw::parse_config(edited("\"priority\": 80", "\"priority\": 80, \"warm_lead_us\": 1500"), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/rt/warm_lead_us");
}

TEST(FirmwareConfig, WrongType) {
  const std::string text = edited("\"v_des_mps\": 0.56", "\"v_des_mps\": \"fast\"");
  const auto r = fw::parse_config(text, "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/v_des_mps");
  EXPECT_NE(r.error.reason.find("expected a number"), std::string::npos);
  EXPECT_EQ(r.error.line, line_of(text, "\"v_des_mps\": \"fast\""));
}

TEST(FirmwareConfig, UnknownKeyRefused) {
  const std::string text = edited("\"lock_memory\": true", "\"lock_memroy\": true");
  const auto r = fw::parse_config(text, "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/rt/lock_memroy");
  EXPECT_EQ(r.error.reason.rfind("unknown field \"lock_memroy\" (known: ", 0), 0u) << r.error.reason;
  EXPECT_NE(r.error.reason.find("lock_memory"), std::string::npos)
      << r.error.reason;  // names the keys it knows
  EXPECT_EQ(r.error.line, line_of(text, "\"lock_memroy\""));
}

TEST(FirmwareConfig, MissingKey) {
  auto j = nlohmann::json::parse(default_text());
  j["joints"]["r_knee"].erase("tau_max_Nm");
  const std::string text = j.dump(2);
  const auto r = fw::parse_config(text, "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/joints/r_knee/tau_max_Nm");
  EXPECT_EQ(r.error.reason, "missing required field \"tau_max_Nm\"");
  EXPECT_EQ(r.error.line, line_of(text, "\"r_knee\": {"));  // the parent object's line
}

TEST(FirmwareConfig, DuplicateNodeIdOnABus) {
  auto j = with_explicit_nodes();
  j["nodes"][1]["id"] = 1;  // l_hip_y takes l_hip_x's id on can1
  const auto r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/nodes/1/id");
  EXPECT_NE(r.error.reason.find("already used"), std::string::npos) << r.error.reason;
}

TEST(FirmwareConfig, UnknownBusAndJoint) {
  auto j = with_explicit_nodes();
  j["nodes"][3]["bus"] = "can9";
  auto r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/nodes/3/bus");
  j = with_explicit_nodes();
  j["nodes"][3]["joint"] = "l_ankle";
  r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/nodes/3/joint");
}

TEST(FirmwareConfig, MissingJointNode) {
  auto j = with_explicit_nodes();
  j["nodes"].erase(5);
  const auto r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/nodes");
  EXPECT_NE(r.error.reason.find("r_hip_y"), std::string::npos) << r.error.reason;
}

TEST(FirmwareConfig, LimitsAndSigns) {
  auto j = nlohmann::json::parse(default_text());
  j["joints"]["l_knee"]["q_min_rad"] = 3.0;
  auto r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/joints/l_knee/q_max_rad");
  j = nlohmann::json::parse(default_text());
  j["joints"]["l_knee"]["sign"] = 0.5;
  r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/joints/l_knee/sign");
  j = nlohmann::json::parse(default_text());
  j["joints"]["l_knee"]["sign"] = -1;
  j["joints"]["l_knee"]["offset_rad"] = 0.25;
  r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_TRUE(r.config) << r.error.message();
  EXPECT_EQ(r.config->joints[3].sign, -1.0);
  EXPECT_EQ(r.config->joints[3].offset_rad, 0.25);
}

TEST(FirmwareConfig, PerNodeDeadline) {
  auto j = with_explicit_nodes();
  j["nodes"][12]["deadline_ms"] = 12.5;
  auto r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_TRUE(r.config) << r.error.message();
  EXPECT_EQ(r.config->limits.node_deadline_ns[12], 12'500'000);
  EXPECT_EQ(r.config->limits.node_deadline_ns[11], 23'750'000);  // hold_cycles.drive = 8: (8 + 1.5) periods
  j["nodes"][12]["deadline_ms"] = 1.0;                           // below one period
  r = fw::parse_config(j.dump(2), "f.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/nodes/12/deadline_ms");
}

TEST(FirmwareConfig, UnreadableFile) {
  const auto r = fw::load_config("/nonexistent/stride.json");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.line, 0);
  EXPECT_EQ(r.error.reason, "cannot open the file");
}

// The walk section: read into FirmwareConfig::walk; a bad value names its key and line.
TEST(FirmwareConfig, WalkSection) {
  const fw::ConfigResult ok =
      fw::parse_config(edited("\"min_swing_s\": 0.12", "\"min_swing_s\": 0.15"), "walk.json");
  ASSERT_TRUE(ok.config) << ok.error.message();
  EXPECT_DOUBLE_EQ(ok.config->walk.min_swing_s, 0.15);
  const std::string text = edited("\"seek_ground_mps2\": 12.0", "\"seek_ground_mps2\": -1");
  const fw::ConfigResult bad = fw::parse_config(text, "walk.json");
  ASSERT_FALSE(bad.config);
  EXPECT_EQ(bad.error.path, "/walk/seek_ground_mps2");
  EXPECT_EQ(bad.error.line, line_of(text, "\"seek_ground_mps2\""));
  const fw::ConfigResult typo = fw::parse_config(edited("\"min_swing_s\"", "\"min_swing_sec\""), "walk.json");
  ASSERT_FALSE(typo.config);
  EXPECT_EQ(typo.error.path, "/walk/min_swing_sec");
}

// walk.planner and walk.dcm: the default file's values are DcmConfig's defaults; the
// planner is chosen by name; a DCM value out of range, an inconsistent pair or an
// unknown key is refused with its path.
TEST(FirmwareConfig, WalkPlannerAndDcmSection) {
  const fw::ConfigResult def = fw::parse_config(default_text(), "walk.json");
  ASSERT_TRUE(def.config) << def.error.message();
  EXPECT_EQ(def.config->walk.planner, fw::WalkPlanner::kIcs);
  const stride::core::dcm::DcmConfig d{};
  const stride::core::dcm::DcmConfig& got = def.config->walk.dcm;
  EXPECT_DOUBLE_EQ(got.step_time_nominal_s, d.step_time_nominal_s);
  EXPECT_DOUBLE_EQ(got.step_time_min_s, d.step_time_min_s);
  EXPECT_DOUBLE_EQ(got.step_time_max_s, d.step_time_max_s);
  EXPECT_DOUBLE_EQ(got.double_support_s, d.double_support_s);
  EXPECT_DOUBLE_EQ(got.double_support_min_s, d.double_support_min_s);
  EXPECT_DOUBLE_EQ(got.double_support_max_s, d.double_support_max_s);
  EXPECT_DOUBLE_EQ(got.double_support_dcm_tolerance_m, d.double_support_dcm_tolerance_m);
  EXPECT_DOUBLE_EQ(got.step_width_nominal_m, d.step_width_nominal_m);
  EXPECT_DOUBLE_EQ(got.nominal_speed_gain, d.nominal_speed_gain);
  EXPECT_DOUBLE_EQ(got.nominal_speed_rate_mps2, d.nominal_speed_rate_mps2);
  EXPECT_DOUBLE_EQ(got.speed_integral_gain_1ps, d.speed_integral_gain_1ps);
  EXPECT_DOUBLE_EQ(got.speed_correction_max_mps, d.speed_correction_max_mps);
  EXPECT_DOUBLE_EQ(got.step_length_min_m, d.step_length_min_m);
  EXPECT_DOUBLE_EQ(got.step_length_max_m, d.step_length_max_m);
  EXPECT_DOUBLE_EQ(got.step_width_min_m, d.step_width_min_m);
  EXPECT_DOUBLE_EQ(got.step_width_max_m, d.step_width_max_m);
  EXPECT_DOUBLE_EQ(got.weight_step_x, d.weight_step_x);
  EXPECT_DOUBLE_EQ(got.weight_step_y, d.weight_step_y);
  EXPECT_DOUBLE_EQ(got.weight_tau, d.weight_tau);
  EXPECT_DOUBLE_EQ(got.weight_offset_x, d.weight_offset_x);
  EXPECT_DOUBLE_EQ(got.weight_offset_y, d.weight_offset_y);
  EXPECT_DOUBLE_EQ(got.dcm_gain_1ps, d.dcm_gain_1ps);
  EXPECT_DOUBLE_EQ(got.cop_half_length_m, d.cop_half_length_m);
  EXPECT_DOUBLE_EQ(got.cop_half_width_m, d.cop_half_width_m);
  EXPECT_DOUBLE_EQ(got.swing_height_m, d.swing_height_m);
  EXPECT_DOUBLE_EQ(got.swing_apex_fraction, d.swing_apex_fraction);
  EXPECT_DOUBLE_EQ(got.swing_min_horizon_s, d.swing_min_horizon_s);
  EXPECT_DOUBLE_EQ(got.swing_max_accel_mps2, d.swing_max_accel_mps2);
  EXPECT_DOUBLE_EQ(got.swing_terminal_s, d.swing_terminal_s);
  EXPECT_DOUBLE_EQ(got.transition_threshold_s, d.transition_threshold_s);
  EXPECT_DOUBLE_EQ(got.control_period_s, d.control_period_s);
  EXPECT_DOUBLE_EQ(got.gravity_mps2, d.gravity_mps2);
  EXPECT_DOUBLE_EQ(got.mass_kg, d.mass_kg);
  EXPECT_DOUBLE_EQ(got.lipm_height_m, d.lipm_height_m);
  EXPECT_EQ(got.qp_max_iterations, d.qp_max_iterations);

  const fw::ConfigResult dcm =
      fw::parse_config(edited("\"planner\": \"ics\"", "\"planner\": \"dcm\""), "walk.json");
  ASSERT_TRUE(dcm.config) << dcm.error.message();
  EXPECT_EQ(dcm.config->walk.planner, fw::WalkPlanner::kDcm);
  EXPECT_STREQ(fw::walk_planner_name(dcm.config->walk.planner), "dcm");
  const fw::ConfigResult tuned =
      fw::parse_config(edited("\"dcm_gain_1ps\": 3.0", "\"dcm_gain_1ps\": 4.5"), "walk.json");
  ASSERT_TRUE(tuned.config) << tuned.error.message();
  EXPECT_DOUBLE_EQ(tuned.config->walk.dcm.dcm_gain_1ps, 4.5);

  const std::string unknown_planner = edited("\"planner\": \"ics\"", "\"planner\": \"lqr\"");
  const fw::ConfigResult up = fw::parse_config(unknown_planner, "walk.json");
  ASSERT_FALSE(up.config);
  EXPECT_EQ(up.error.path, "/walk/planner");
  EXPECT_EQ(up.error.line, line_of(unknown_planner, "\"planner\""));
  const fw::ConfigResult range =
      fw::parse_config(edited("\"weight_tau\": 5.0", "\"weight_tau\": 0"), "walk.json");
  ASSERT_FALSE(range.config);
  EXPECT_EQ(range.error.path, "/walk/dcm/weight_tau");
  const fw::ConfigResult order =
      fw::parse_config(edited("\"step_time_min_s\": 0.25", "\"step_time_min_s\": 0.5"), "walk.json");
  ASSERT_FALSE(order.config);
  EXPECT_EQ(order.error.path, "/walk/dcm/step_time_nominal_s");
  const fw::ConfigResult typo = fw::parse_config(edited("\"dcm_gain_1ps\"", "\"dcm_gain\""), "walk.json");
  ASSERT_FALSE(typo.config);
  EXPECT_EQ(typo.error.path, "/walk/dcm/dcm_gain");
  const fw::ConfigResult iters =
      fw::parse_config(edited("\"qp_max_iterations\": 20", "\"qp_max_iterations\": 2.5"), "walk.json");
  ASSERT_FALSE(iters.config);
  EXPECT_EQ(iters.error.path, "/walk/dcm/qp_max_iterations");
}

// The estimator and lowlevel sections: absent = the core's defaults; read into
// FirmwareConfig::estimator / lowlevel; a bad value or an unknown key names its path.
TEST(FirmwareConfig, EstimatorAndLowLevelSections) {
  const fw::ConfigResult def = fw::parse_config(default_text(), "default.json");
  ASSERT_TRUE(def.config) << def.error.message();
  const stride::core::estimation::EstimatorConfig core_est{};
  EXPECT_EQ(def.config->estimator.debounce_contact, core_est.debounce_contact);
  EXPECT_EQ(def.config->estimator.filter_joint_vel, core_est.filter_joint_vel);
  EXPECT_EQ(def.config->estimator.fuse_imu, core_est.fuse_imu);
  EXPECT_EQ(def.config->estimator.estimate_tilt_bias, core_est.estimate_tilt_bias);
  EXPECT_DOUBLE_EQ(def.config->estimator.contact_on_N, core_est.contact_on_N);
  // The shipped file's lowlevel section (rigid soles), the rest the core's defaults.
  EXPECT_TRUE(def.config->lowlevel.swing_ankle_hold);
  EXPECT_DOUBLE_EQ(def.config->lowlevel.distribution.cop_corner_sum, 1.3);
  EXPECT_DOUBLE_EQ(def.config->lowlevel.distribution.cop_margin,
                   stride::core::lowlevel::LowLevelConfig{}.distribution.cop_margin);

  const std::string sections =
      "\"estimator\": {\"debounce_contact\": true, \"filter_joint_vel\": true, \"fuse_imu\": true, "
      "\"joint_vel_sigma_radps\": 0.08, \"p_T_imu_m\": [0.01, 0.0, 0.25]},\n"
      "  \"lowlevel\": {\"swing_ankle_hold\": true, \"swing_ankle_kp_Nm_per_rad\": 30},\n  \"walk\": {";
  const fw::ConfigResult ok =
      fw::parse_config(edited("\"walk\": {", sections, default_text_without_lowlevel()), "est.json");
  ASSERT_TRUE(ok.config) << ok.error.message();
  EXPECT_TRUE(ok.config->estimator.debounce_contact);
  EXPECT_TRUE(ok.config->estimator.filter_joint_vel);
  EXPECT_TRUE(ok.config->estimator.fuse_imu);
  EXPECT_FALSE(ok.config->estimator.estimate_tilt_bias);
  EXPECT_DOUBLE_EQ(ok.config->estimator.joint_vel_sigma_radps, 0.08);
  EXPECT_DOUBLE_EQ(ok.config->estimator.p_T_imu_m[2], 0.25);
  EXPECT_TRUE(ok.config->lowlevel.swing_ankle_hold);
  EXPECT_DOUBLE_EQ(ok.config->lowlevel.swing_ankle_kp_Nm_per_rad, 30.0);

  const fw::ConfigResult typo = fw::parse_config(
      edited("\"walk\": {", "\"estimator\": {\"fuse_imu_\": true},\n  \"walk\": {"), "est.json");
  ASSERT_FALSE(typo.config);
  EXPECT_EQ(typo.error.path, "/estimator/fuse_imu_");
  const fw::ConfigResult off = fw::parse_config(
      edited("\"walk\": {", "\"estimator\": {\"contact_off_N\": 70},\n  \"walk\": {"), "est.json");
  ASSERT_FALSE(off.config);
  EXPECT_EQ(off.error.path, "/estimator/contact_off_N");
  const fw::ConfigResult tau = fw::parse_config(
      edited("\"walk\": {", "\"lowlevel\": {\"swing_ankle_tau_max_Nm\": 500},\n  \"walk\": {",
             default_text_without_lowlevel()),
      "est.json");
  ASSERT_FALSE(tau.config);
  EXPECT_EQ(tau.error.path, "/lowlevel/swing_ankle_tau_max_Nm");
}

// The README's configuration reference is the loader's declaration, printed.
TEST(FirmwareConfig, ReadmeReferenceIsTheDeclaration) {
  std::ifstream in(STRIDE_FW_README);
  ASSERT_TRUE(in) << STRIDE_FW_README;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string readme = ss.str();
  const std::string begin =
      "<!-- BEGIN config-reference: generated by stride-config-reference, do not edit -->\n";
  const std::string end = "<!-- END config-reference -->";
  const auto b = readme.find(begin);
  ASSERT_NE(b, std::string::npos) << "no BEGIN config-reference marker in " << STRIDE_FW_README;
  const auto e = readme.find(end, b);
  ASSERT_NE(e, std::string::npos) << "no END config-reference marker in " << STRIDE_FW_README;
  const std::string in_readme = readme.substr(b + begin.size(), e - b - begin.size());
  EXPECT_EQ(in_readme, fw::config_reference_markdown())
      << "firmware/README.md's configuration reference differs from the declaration tables; regenerate it "
         "with "
         "build/bin/stride-config-reference";
}

// The core's tunables are settable from the file; absent, they are the core's defaults.
TEST(FirmwareConfig, CoreTunablesDefaultToTheCoresAndAreSettable) {
  const auto def = fw::load_config(STRIDE_FW_DEFAULT_CONFIG);
  ASSERT_TRUE(def.config) << def.error.message();
  const stride::core::policy::CoordinatorConfig cc{};
  EXPECT_EQ(def.config->coordinator.search, cc.search);
  EXPECT_EQ(def.config->coordinator.transition_threshold_s, cc.transition_threshold_s);
  EXPECT_EQ(def.config->coordinator.terminal_swing.effort_weight, cc.terminal_swing.effort_weight);
  EXPECT_EQ(def.config->coordinator.fits.num_candidates, cc.fits.num_candidates);
  EXPECT_EQ(def.config->lowlevel.kp_torso_Nmprad, stride::core::lowlevel::LowLevelConfig{}.kp_torso_Nmprad);
  EXPECT_EQ(def.config->standing.mass_kg, stride::core::policy::StandingConfig{}.mass_kg);

  const std::string text =
      edited("\"auto_stand\": true,",
             "\"auto_stand\": true,\n  \"coordinator\": {\"search\": \"fits\", \"fits_num_candidates\": 5, "
             "\"terminal_effort_weight\": [1e-3, 2e-3, 3e-3], \"scan_prefetch\": false},\n"
             "  \"standing\": {\"lipm_height_m\": 0.9},\n"
             "  \"lowlevel\": {\"kp_torso_Nmprad\": 1000, \"weights_swing\": 2e5, \"mu\": 0.8},",
             default_text_without_lowlevel());
  const auto r = fw::parse_config(text, "f.json");
  ASSERT_TRUE(r.config) << r.error.message();
  EXPECT_EQ(r.config->coordinator.search, stride::core::policy::CoordinatorConfig::Search::kFits);
  EXPECT_EQ(r.config->coordinator.fits.num_candidates, 5);
  EXPECT_DOUBLE_EQ(r.config->coordinator.terminal_swing.effort_weight[2], 3e-3);
  EXPECT_FALSE(r.config->coordinator.scan.prefetch);
  EXPECT_DOUBLE_EQ(r.config->standing.lipm_height_m, 0.9);
  EXPECT_DOUBLE_EQ(r.config->lowlevel.kp_torso_Nmprad, 1000.0);
  EXPECT_DOUBLE_EQ(r.config->lowlevel.weights.swing, 2e5);
  EXPECT_DOUBLE_EQ(r.config->lowlevel.distribution.mu, 0.8);

  const std::string bad =
      edited("\"auto_stand\": true,", "\"auto_stand\": true,\n  \"coordinator\": {\"search\": \"brute\"},");
  const auto rb = fw::parse_config(bad, "f.json");
  ASSERT_FALSE(rb.config);
  EXPECT_EQ(rb.error.path, "/coordinator/search");
  EXPECT_EQ(rb.error.reason, "unknown value \"brute\" (one of: table_scan, fits)");
  EXPECT_EQ(rb.error.line, line_of(bad, "\"coordinator\""));
  EXPECT_EQ(
      rb.error.message().rfind("f.json:" + std::to_string(rb.error.line) + ":" +
                                   std::to_string(rb.error.column) + ": /coordinator/search: unknown value",
                               0),
      0u)
      << rb.error.message();
}

// The bus topology has one source: without "nodes" the file's nodes are the protocol's
// on default_bus_map(); written out explicitly they read back the same.
TEST(FirmwareConfig, NodesDeriveFromTheDefaultBusMap) {
  const auto d = fw::parse_config(default_text(), "default");
  ASSERT_TRUE(d.config) << d.error.message();
  const auto map = stride::drivers::default_bus_map();
  ASSERT_EQ(d.config->nodes.size(), static_cast<std::size_t>(stride::drivers::proto::kNumNodes));
  for (std::size_t k = 0; k < d.config->nodes.size(); ++k) {
    const fw::NodeConfig& n = d.config->nodes[k];
    EXPECT_EQ(n.id, stride::drivers::proto::kAllNodes[k]) << n.name;
    EXPECT_EQ(static_cast<int>(n.bus), map.bus_of(n.id)) << n.name;
  }
  EXPECT_EQ(d.config->nodes[12].name, "imu");
  EXPECT_EQ(d.config->nodes[13].name, "foot_left");
  const auto e = fw::parse_config(with_explicit_nodes().dump(2), "explicit");
  ASSERT_TRUE(e.config) << e.error.message();
  ASSERT_EQ(e.config->nodes.size(), d.config->nodes.size());
  for (std::size_t k = 0; k < d.config->nodes.size(); ++k) {
    EXPECT_EQ(e.config->nodes[k].name, d.config->nodes[k].name);
    EXPECT_EQ(e.config->nodes[k].id, d.config->nodes[k].id);
    EXPECT_EQ(e.config->nodes[k].bus, d.config->nodes[k].bus);
    EXPECT_EQ(e.config->nodes[k].index, d.config->nodes[k].index);
    EXPECT_EQ(e.config->nodes[k].deadline_ns, d.config->nodes[k].deadline_ns);
  }
  EXPECT_EQ(e.config->limits.node_deadline_ns, d.config->limits.node_deadline_ns);
  // Without nodes, the buses must be the map's.
  auto three = nlohmann::json::parse(default_text());
  three["buses"].erase(3);
  const auto r = fw::parse_config(three.dump(2), "three");
  ASSERT_FALSE(r.config);
  EXPECT_EQ(r.error.path, "/buses");
}
