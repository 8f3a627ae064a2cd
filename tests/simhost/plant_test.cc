// Plant profiles: the shipped ideal profile is every default, realistic parses, a
// profile may name a base and override it, a scenario's plant section takes a name or
// an object, and every malformed profile names its file, line and JSON pointer.
#include "stride/simhost/plant.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stride/simhost/scenario.h"

namespace stride::simhost {
namespace {

std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

TEST(Plant, IdealProfileIsEveryDefault) {
  Plant p;
  std::string err;
  ASSERT_TRUE(load_plant("ideal", p, &err)) << err;
  EXPECT_EQ(plant_to_json(p), plant_to_json(Plant{}));
}

TEST(Plant, RealisticProfileHasTheIssuesNumbers) {
  Plant p;
  std::string err;
  ASSERT_TRUE(load_plant("realistic", p, &err)) << err;
  EXPECT_EQ(p.name, "realistic");
  EXPECT_NEAR(p.sensors.encoder.resolution_rad, 2.0 * M_PI / 65536.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.sensors.encoder.noise_rad, 5e-5);
  EXPECT_TRUE(p.sensors.joint_velocity.differentiated);
  EXPECT_DOUBLE_EQ(p.sensors.joint_velocity.drive_rate_hz, 2000.0);
  EXPECT_DOUBLE_EQ(p.sensors.joint_velocity.lowpass_hz, 100.0);
  EXPECT_DOUBLE_EQ(p.sensors.gyro.noise_density_dps_rthz, 0.005);
  EXPECT_DOUBLE_EQ(p.sensors.gyro.bias_dps, 0.05);
  EXPECT_DOUBLE_EQ(p.sensors.gyro.bias_instability_dph, 8.0);
  EXPECT_DOUBLE_EQ(p.sensors.accel.noise_density_ug_rthz, 25.0);
  EXPECT_DOUBLE_EQ(p.sensors.accel.bias_mg, 2.0);
  EXPECT_DOUBLE_EQ(p.sensors.ahrs.tilt_bias_deg, 0.5);
  EXPECT_DOUBLE_EQ(p.sensors.ahrs.tilt_noise_deg, 0.1);
  EXPECT_DOUBLE_EQ(p.sensors.ahrs.yaw_drift_deg_per_min, 1.0);
  EXPECT_DOUBLE_EQ(p.sensors.foot_ft.force_noise_N, 2.0);
  EXPECT_DOUBLE_EQ(p.sensors.foot_ft.force_offset_max_N, 10.0);
  EXPECT_DOUBLE_EQ(p.sensors.foot_ft.moment_noise_Nm, 0.2);
  EXPECT_EQ(p.actuators.servo_order, 1);
  EXPECT_DOUBLE_EQ(p.actuators.bandwidth_hz, 25.0);
  EXPECT_DOUBLE_EQ(p.actuators.torque_noise_Nm, 1.0);
  EXPECT_EQ(p.actuators.transport_delay_periods, 1);
  EXPECT_DOUBLE_EQ(p.actuators.coulomb_Nm, 2.0);
  EXPECT_DOUBLE_EQ(p.actuators.viscous_Nms_per_rad, 1.0);
  EXPECT_DOUBLE_EQ(p.body.payload_kg, 3.0);
  EXPECT_DOUBLE_EQ(p.body.payload_p_T_m[0], 0.05);
  EXPECT_DOUBLE_EQ(p.body.mass_error_max_frac, 0.05);
  EXPECT_DOUBLE_EQ(p.body.com_error_max_m, 0.01);
  EXPECT_EQ(p.feet.model, "rigid");
  EXPECT_DOUBLE_EQ(p.ground.mu, 0.6);
}

TEST(Plant, EveryGroupOfRealisticSaysWhy) {
  std::ifstream in(std::string(STRIDE_PLANTS_DIR) + "/realistic.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* g : {"actuators", "body", "feet", "ground", "can"}) EXPECT_TRUE(j[g].contains("why")) << g;
  for (const char* g : {"encoder", "joint_velocity", "gyro", "accel", "ahrs", "foot_ft"})
    EXPECT_TRUE(j["sensors"][g].contains("why")) << g;
}

TEST(Plant, ToJsonRoundTripsEveryField) {
  Plant p;
  std::string err;
  ASSERT_TRUE(load_plant("realistic", p, &err)) << err;
  p.ground.boxes.push_back({{1.0, 0.5}, {0.4, 2.0}, 0.02});
  p.sensors.latency_periods = 2;
  const std::string js = plant_to_json(p);
  const std::string f = write_tmp("roundtrip_plant.json", js);
  Plant q;
  ASSERT_TRUE(load_plant(f, q, &err)) << err;
  EXPECT_EQ(plant_to_json(q), js);
  // Every field is written: 54 fields (arrays are one field) and the name.
  const nlohmann::json j = nlohmann::json::parse(js);
  std::function<int(const nlohmann::json&)> leaves = [&](const nlohmann::json& v) {
    if (!v.is_object()) return 1;
    int n = 0;
    for (const auto& e : v) n += leaves(e);
    return n;
  };
  EXPECT_EQ(leaves(j), 55);
  EXPECT_EQ(j["sensors"]["latency_periods"], 2);
  EXPECT_EQ(j["ground"]["boxes"][0]["height_m"], 0.02);
}

TEST(Plant, EveryFieldIsDocumented) {
  std::ifstream in(STRIDE_SIMHOST_README);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  ASSERT_FALSE(doc.empty());
  std::function<void(const nlohmann::json&, const std::string&)> walk = [&](const nlohmann::json& v,
                                                                            const std::string& path) {
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end(); ++it)
        walk(*it, path.empty() ? it.key() : path + "." + it.key());
      return;
    }
    if (path == "name") return;
    EXPECT_NE(doc.find("`" + path + "`"), std::string::npos) << path << " is not in simhost/README.md";
  };
  walk(nlohmann::json::parse(plant_to_json(Plant{})), "");
}

TEST(Plant, BaseProfileAndOverrides) {
  const std::string f = write_tmp("derived_plant.json", R"({
  "profile": "realistic",
  "_comment": "realistic with a noisier gyro",
  "sensors": {"gyro": {"bias_dps": 0.5, "why": "a worse IMU"}}
})");
  Plant p;
  std::string err;
  ASSERT_TRUE(load_plant(f, p, &err)) << err;
  EXPECT_DOUBLE_EQ(p.sensors.gyro.bias_dps, 0.5);
  EXPECT_DOUBLE_EQ(p.sensors.gyro.noise_density_dps_rthz, 0.005);  // from the base
  EXPECT_EQ(p.feet.model, "rigid");
  EXPECT_EQ(p.name, "derived_plant");
}

TEST(Plant, ScenarioPlantSection) {
  Scenario a, b, c;
  std::string err;
  ASSERT_TRUE(parse_scenario(R"({"duration_s": 1})", "s.json", a, &err)) << err;
  EXPECT_EQ(plant_to_json(a.plant), plant_to_json(Plant{}));  // absent: ideal
  ASSERT_TRUE(parse_scenario(R"({"duration_s": 1, "plant": "realistic"})", "s.json", b, &err)) << err;
  EXPECT_EQ(b.plant.name, "realistic");
  ASSERT_TRUE(parse_scenario(
      R"({"duration_s": 1, "plant": {"profile": "realistic", "sensors": {"latency_periods": 2}, "ground": {"mu": 0.4}}})",
      "s.json", c, &err))
      << err;
  EXPECT_EQ(c.plant.sensors.latency_periods, 2);
  EXPECT_DOUBLE_EQ(c.plant.ground.mu, 0.4);
  EXPECT_DOUBLE_EQ(c.plant.actuators.bandwidth_hz, 25.0);
  EXPECT_EQ(c.plant.name, "realistic+overrides");
}

TEST(Plant, ScenarioBusFaultUndetectedRate) {
  Scenario sc;
  std::string err;
  ASSERT_TRUE(parse_scenario(
      R"({"duration_s": 1, "faults": [{"t_s": 0, "type": "bus", "corrupt_rate": 0.1, "undetected_rate": 0.001}]})",
      "s.json", sc, &err))
      << err;
  ASSERT_EQ(sc.faults.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.faults[0].bus_faults.corrupt_rate, 0.1);
  EXPECT_DOUBLE_EQ(sc.faults[0].bus_faults.undetected_rate, 0.001);
  EXPECT_FALSE(
      parse_scenario(R"({"duration_s": 1, "faults": [{"t_s": 0, "type": "bus", "undetected_rate": 2}]})",
                     "s.json", sc, &err));
  EXPECT_NE(err.find("/faults/0/undetected_rate: value 2 out of range"), std::string::npos) << err;
}

struct Bad {
  const char* text;
  const char* expect;
};

TEST(Plant, ProfileErrorsNameFileLineAndPointer) {
  const Bad cases[] = {
      {"{\n  \"sensors\": {\n    \"gyro\": {\"bias_dps\": 0.1,\n      \"bias_dsp\": 1}}\n}",
       ":4:19: /sensors/gyro/bias_dsp: unknown field \"bias_dsp\""},
      {"{\n  \"actuators\": {\n    \"servo_order\": \"first\"\n  }\n}",
       ":3:20: /actuators/servo_order: expected an integer"},
      {"{\n  \"sensors\": {\"encoder\": {\n    \"noise_rad\": true}}\n}",
       ":3:18: /sensors/encoder/noise_rad: expected a number"},
      {"{\n\n  \"ground\": {\"mu\": 3.5}\n}", ":3:20: /ground/mu: value 3.5 out of range [0, 2]"},
      {"{\"feet\": {\n \"model\": \"soft\"}}",
       ":2:11: /feet/model: unknown value \"soft\" (one of: point,rigid)"},
      {"{\"actuators\": {\"servo_order\": 1}}",
       "/actuators/bandwidth_hz: a servo of order 1 needs bandwidth_hz > 0"},
      {"{\"sensors\": {\"latency_periods\": 1.5}}", "/sensors/latency_periods: expected an integer"},
      {"{\"profile\": \"no_such_profile\"}", ":1:13: /profile: no plant profile"},
      {"{\"ground\": {\"boxes\": [{\"center_xy_m\": [0, 0], \"size_xy_m\": [1]}]}}",
       "/ground/boxes/0/size_xy_m: expected an array of 2 numbers"},
      {"{\"sensors\": [1, 2]}", "/sensors: expected an object"},
      {"{\"sensors\": {\"gyro\": {\"bias_dps\": 0.1}}\n\"x\": 1}", ":2:3: JSON"},
  };
  int i = 0;
  for (const Bad& c : cases) {
    const std::string f = write_tmp("bad_plant_" + std::to_string(i++) + ".json", c.text);
    Plant p;
    std::string err;
    EXPECT_FALSE(load_plant(f, p, &err)) << c.text;
    EXPECT_EQ(err.rfind(f + ":", 0), 0u) << err;  // starts with the file name
    EXPECT_NE(err.find(c.expect), std::string::npos) << "got: " << err << "\nwanted: " << c.expect;
  }
}

TEST(Plant, ScenarioPlantErrorsNameTheScenarioLine) {
  Scenario sc;
  std::string err;
  EXPECT_FALSE(parse_scenario(
      "{\"duration_s\": 1,\n \"plant\": {\"profile\": \"ideal\",\n  \"sensors\": {\"gyro\": 3}}}", "s.json",
      sc, &err));
  EXPECT_NE(err.find("s.json:3:23: /plant/sensors/gyro: expected an object"), std::string::npos) << err;
  EXPECT_FALSE(parse_scenario("{\"duration_s\": 1,\n \"plant\": \"no_such_profile\"}", "s.json", sc, &err));
  EXPECT_NE(err.find("s.json:2:11: /plant: no plant profile"), std::string::npos) << err;
  // An error inside a named profile file names that file.
  const std::string f = write_tmp("bad_in_scenario.json", "{\n \"ground\": {\"mu\": -1}}");
  EXPECT_FALSE(parse_scenario("{\"duration_s\": 1, \"plant\": \"" + f + "\"}", "s.json", sc, &err));
  EXPECT_NE(err.find(f + ":2:19: /ground/mu: value -1 out of range"), std::string::npos) << err;
}

TEST(Plant, PlantsDirFromTheEnvironment) {
  const std::string dir = ::testing::TempDir() + "/plants_env";
  std::system(("mkdir -p " + dir).c_str());
  std::ofstream(dir + "/mine.json") << R"({"sensors": {"latency_periods": 3}})";
  ::setenv("STRIDE_PLANTS_DIR", dir.c_str(), 1);
  Plant p;
  std::string err;
  const bool ok = load_plant("mine", p, &err);
  ::unsetenv("STRIDE_PLANTS_DIR");
  ASSERT_TRUE(ok) << err;
  EXPECT_EQ(p.sensors.latency_periods, 3);
  EXPECT_EQ(p.name, "mine");
}

}  // namespace
}  // namespace stride::simhost
