// The controlled stop into stand (firmware/README.md, "Fault responses"): a fault that
// persists past its hold bound but still allows standing makes the walk finish its step,
// stop, and hand over to stand; the robot ends standing, not in safe stop. The whole chain:
// the firmware cycle against the simulated robot over in-process CAN, in lockstep.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

// walk_from_rest.json (0.56 m/s from 0.5 s) with one fault from 4 s, `duration_s` of run.
sh::Scenario walk_with_fault(const std::string& fault_json, double duration_s) {
  sh::Scenario sc;
  std::string err;
  std::ifstream f(std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/walk_from_rest.json");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  const std::string key = "\"pushes\": [],";
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, key.size(), key + " \"faults\": [" + fault_json + "],");
  EXPECT_TRUE(sh::parse_scenario(text, "controlled_stop", sc, &err)) << err;
  sc.duration_s = duration_s;
  return sc;
}

// The shipped configuration without its controlled-stop bounds (every node stale past its
// hold bound is a safe stop), written next to the test's binary.
std::string config_without_stop_bounds() {
  std::ifstream in(STRIDE_FW_DEFAULT_CONFIG);
  const std::string path = "controlled_stop_test_nostop.json";
  std::ofstream out(path);
  std::string line;
  int removed = 0;
  while (std::getline(in, line)) {
    if (line.find("\"stop_hold_cycles\"") != std::string::npos ||
        line.find("\"held_fraction_stop\"") != std::string::npos) {
      ++removed;
      continue;
    }
    out << line << '\n';
  }
  EXPECT_EQ(removed, 2);
  return path;
}

ex::RunResult run(const sh::Scenario& sc, const std::string& config,
                 std::optional<stride::firmware::WalkPlanner> planner = std::nullopt) {
  ex::RunOptions o;
  o.firmware_config = config;
  o.planner = planner;
  o.stand = ex::StandKind::kPolicy;
  o.trace_every = 0;
  ex::RunResult r;
  std::string err;
  EXPECT_TRUE(ex::run(sc, o, &r, &err)) << err;
  return r;
}

double first_mode_after(const ex::RunResult& r, const std::string& mode, double t_s) {
  for (const auto& [t, m] : r.mode_changes)
    if (m == mode && t >= t_s) return t;
  return -1.0;
}

}  // namespace

// The left foot's force sensor reports a fault for 60 ms while walking (held 8 cycles, then
// past its hold bound, within its stop bound): the walk stops into stand, no safe stop; the
// same run with every stale node a safe stop trips "node data stale".
TEST(ControlledStop, SensorDropoutWhileWalkingEndsStanding) {
  const sh::Scenario sc = walk_with_fault(
      R"({"t_s": 4.0, "duration_s": 0.06, "type": "sensor_fault", "node": "L_FOOT_FT"})", 9.0);
  const ex::RunResult r = run(sc, STRIDE_FW_DEFAULT_CONFIG);
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_EQ(r.final_mode, "stand");
  const double t_walk = first_mode_after(r, "walk", 0.0);
  const double t_stand = first_mode_after(r, "stand", t_walk);
  ASSERT_GT(t_walk, 0.0);
  EXPECT_GT(t_stand, t_walk + 3.0);     // the fault's stop, not a start-up hiccup
  EXPECT_LT(t_stand, r.t_end_s - 1.0);  // the stop took a few steps at most
  EXPECT_LT(std::hypot(r.final_vcom_mps[0], r.final_vcom_mps[1]), 0.1);

  const ex::RunResult without = run(sc, config_without_stop_bounds());
  EXPECT_TRUE(without.tripped);
  EXPECT_EQ(without.trip_reason.rfind("node data stale or missing", 0), 0u) << without.trip_reason;
  EXPECT_EQ(without.final_mode, "safe-stop");
}

// A drive silent past its hold bound and back within its stop bound: the same controlled stop.
TEST(ControlledStop, DriveSilentPastItsHoldBoundEndsStanding) {
  const sh::Scenario sc =
      walk_with_fault(R"({"t_s": 4.0, "duration_s": 0.04, "type": "silent", "node": "R_KNEE"})", 9.0);
  const ex::RunResult r = run(sc, STRIDE_FW_DEFAULT_CONFIG);
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_EQ(r.final_mode, "stand");
}

// The same sensor dropout with the DCM step planner: the walk finishes its step, takes
// the step that brings the feet together, holds the double support until the robot is
// slow, and hands over to stand.
TEST(ControlledStop, DcmPlannerStopsIntoStand) {
  const sh::Scenario sc = walk_with_fault(
      R"({"t_s": 4.0, "duration_s": 0.06, "type": "sensor_fault", "node": "L_FOOT_FT"})", 9.0);
  const ex::RunResult r = run(sc, STRIDE_FW_DEFAULT_CONFIG, stride::firmware::WalkPlanner::kDcm);
  EXPECT_EQ(r.walk_planner, "dcm");
  EXPECT_FALSE(r.tripped) << r.trip_reason;
  EXPECT_FALSE(r.sim.fell) << r.sim.fall_reason;
  EXPECT_EQ(r.final_mode, "stand");
  const double t_walk = first_mode_after(r, "walk", 0.0);
  const double t_stand = first_mode_after(r, "stand", t_walk);
  ASSERT_GT(t_walk, 0.0);
  EXPECT_GT(t_stand, t_walk + 3.0);
  EXPECT_LT(t_stand, r.t_end_s - 1.0);
  EXPECT_LT(std::hypot(r.final_vcom_mps[0], r.final_vcom_mps[1]), 0.1);
}
