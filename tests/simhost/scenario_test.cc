// Scenario files: a full example parses; every malformed case names line and field.
#include "stride/simhost/scenario.h"

#include <gtest/gtest.h>

#include <fstream>

namespace stride::simhost {
namespace {

TEST(Scenario, FullExampleParses) {
  const std::string text = R"({
  "name": "walk_push",
  "duration_s": 12,
  "step_s": 0.0005,
  "seed": 7,
  "actuator_lag_s": 0.005,
  "initial": {"knee_rad": 0.5, "p_xy_m": [0.1, 0.0], "v_W_mps": [0.2, 0, 0], "hold_until_torque": false},
  "commands": [{"t_s": 0, "cmd": "start"}, {"t_s": 5, "cmd": "v_des", "v_mps": 0.25}, {"t_s": 11, "cmd": "stop"}],
  "pushes": [
    {"t_s": 2.0, "duration_s": 0.1, "force_N": [0, 300, 0]},
    {"after": "left_liftoff", "occurrence": 5, "delay_s": 0.2, "impulse_Ns": 30, "direction_deg": 90}
  ],
  "faults": [
    {"t_s": 3, "duration_s": 0.5, "type": "silent", "node": "L_KNEE"},
    {"t_s": 4, "type": "drive_fault", "node": 2},
    {"t_s": 4, "type": "sensor_fault", "node": "IMU", "duration_s": 0.1},
    {"t_s": 6, "duration_s": 1, "type": "bus", "bus": 1, "loss_rate": 0.01, "corrupt_rate": 0.001, "delay_s": 0.0002},
    {"t_s": 8, "type": "bus_off", "bus": 2}
  ],
  "speed_window_s": [6, 12]
})";
  Scenario sc;
  std::string err;
  ASSERT_TRUE(parse_scenario(text, "x.json", sc, &err)) << err;
  EXPECT_EQ(sc.name, "walk_push");
  EXPECT_EQ(sc.seed, 7u);
  ASSERT_EQ(sc.commands.size(), 3u);
  EXPECT_EQ(sc.commands[1].kind, CommandSpec::Kind::kVdes);
  EXPECT_DOUBLE_EQ(sc.commands[1].v_des_mps, 0.25);
  ASSERT_EQ(sc.pushes.size(), 2u);
  EXPECT_TRUE(sc.pushes[1].at_phase);
  EXPECT_EQ(sc.pushes[1].event, GaitEvent::kLeftLiftoff);
  EXPECT_EQ(sc.pushes[1].occurrence, 5);
  EXPECT_NEAR(sc.pushes[1].force_W_N[1], 300.0, 1e-9);  // 30 N s over 0.1 s, to the left
  EXPECT_NEAR(sc.pushes[1].force_W_N[0], 0.0, 1e-9);
  ASSERT_EQ(sc.faults.size(), 5u);
  EXPECT_EQ(sc.faults[0].node.node, 4);  // L_KNEE
  EXPECT_EQ(sc.faults[2].node.node, 0x20);
  EXPECT_TRUE(sc.faults[4].bus_faults.bus_off);
  EXPECT_DOUBLE_EQ(sc.faults[4].duration_s, 0.05);
  EXPECT_FALSE(sc.initial.hold_until_torque);
}

struct BadCase {
  const char* text;
  const char* expect;  // substring of the error
};

TEST(Scenario, ErrorsNameLineAndField) {
  const BadCase cases[] = {
      {"{\n  \"duration_s\": 5,\n  \"pushes\": [\n    {\"t_s\": 1, \"force_N\": [1, 2]}\n  ]\n}",
       "x.json:4:27: /pushes/0/force_N: expected an array of 3 numbers"},
      {"{\n  \"duration_s\": 5,\n  \"pushes\": [ {\"t_s\": 1 \"force_N\": [1,2,3]} ]\n}",
       "x.json:3:33: JSON"},
      {"{\n\n  \"duraton_s\": 5\n}", "x.json:3:16: /duraton_s: unknown field"},
      {"{\n  \"name\": \"a\"\n}", "missing required field \"duration_s\""},
      {"{\"duration_s\": 5,\n \"step_s\": 0.0007}", "x.json:2:12: /step_s: must divide"},
      {"{\"duration_s\": 5,\n \"faults\": [\n {\"t_s\": 1,\n  \"type\": \"silent\",\n  \"node\": "
       "\"L_ANKLE\"}]}",
       "x.json:5:11: /faults/0/node: unknown node \"L_ANKLE\""},
      {"{\"duration_s\": 5, \"commands\": [{\"t_s\": 1, \"cmd\": \"jump\"}]}",
       "/commands/0/cmd: unknown command"},
      {"{\"duration_s\": 5, \"pushes\": [{\"after\": \"left_liftof\", \"force_N\": [0,0,0]}]}",
       "/pushes/0/after: unknown gait event"},
      {"{\"duration_s\": -1}", "/duration_s: value -1 out of range"},
      {"{\"duration_s\": 5, \"pushes\": [{\"force_N\": [0,0,0]}]}", "/pushes/0: give exactly one of \"t_s\""},
  };
  for (const BadCase& c : cases) {
    Scenario sc;
    std::string err;
    EXPECT_FALSE(parse_scenario(c.text, "x.json", sc, &err)) << c.text;
    EXPECT_NE(err.find(c.expect), std::string::npos) << "got: " << err << "\nwanted: " << c.expect;
  }
}

TEST(Scenario, ShippedScenariosParse) {
  for (const char* f : {"stand_push.json", "walk_push_phase.json", "faults.json"}) {
    Scenario sc;
    std::string err;
    EXPECT_TRUE(load_scenario(std::string(STRIDE_SIMHOST_SCENARIOS) + "/" + f, sc, &err)) << err;
  }
}

}  // namespace
}  // namespace stride::simhost
