// The plant in whole in-process lockstep sessions: the ideal profile gives the log of a
// session without a plant bit for bit; a realistic plant's log is bitwise reproducible
// from its seed and changes with it; the summary carries the effective plant.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/sim/inprocess.h"
#include "stride/sim/stand_pd.h"
#include "stride/simhost/plant.h"
#include "stride/simhost/session.h"

namespace stride::simhost {
namespace {
using sim::Controller;
using sim::run_lockstep_in_process;
using sim::stand_pd;

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Standing under the PD stand-in with a push and bus faults (loss, CRC errors, delay).
Scenario scenario() {
  Scenario sc;
  sc.name = "plant_session";
  sc.duration_s = 1.5;
  sc.seed = 11;
  sc.commands.push_back({0.0, CommandSpec::Kind::kStart, 0.0});
  sc.pushes.push_back(PushSpec{false, 0.4, GaitEvent::kLeftLiftoff, 1, 0.0, 0.1, {80.0, 30.0, 0.0}});
  sc.faults.push_back(FaultSpec{FaultSpec::Kind::kBus, 0.6, 0.3, {}, -1, BusFaults{0.02, 0.02, 0.0, false}});
  return sc;
}

std::string run(const Scenario& sc, const std::string& name, std::string* summary = nullptr) {
  SessionOptions o;
  o.log_path = ::testing::TempDir() + "/plant_session_" + name + ".bin";
  run_lockstep_in_process(sc, o, {}, drivers::default_bus_map(), summary);
  return slurp(o.log_path);
}

TEST(PlantSession, IdealProfileGivesTheLogWithoutAPlant) {
  Scenario a = scenario(), b = scenario();
  std::string err, sa, sb;
  ASSERT_TRUE(load_plant("ideal", b.plant, &err)) << err;
  const std::string la = run(a, "none", &sa), lb = run(b, "ideal", &sb);
  ASSERT_GT(la.size(), 100000u);
  EXPECT_TRUE(la == lb);
  nlohmann::json ja = nlohmann::json::parse(sa), jb = nlohmann::json::parse(sb);
  for (auto* j : {&ja, &jb})
    for (const char* k : {"wall_s", "real_time_factor", "cpu_s", "real_time_factor_cpu"}) j->erase(k);
  EXPECT_EQ(ja, jb);
  EXPECT_EQ(jb["plant"]["name"], "ideal");
}

TEST(PlantSession, RealisticLogIsReproducibleFromItsSeed) {
  Scenario a = scenario();
  std::string err, summary;
  ASSERT_TRUE(load_plant("realistic", a.plant, &err)) << err;
  const std::string l1 = run(a, "r1", &summary), l2 = run(a, "r2");
  Scenario c = a;
  c.seed = 12;
  const std::string l3 = run(c, "r3");
  const std::string l0 = run(scenario(), "r0");
  EXPECT_TRUE(l1 == l2);
  EXPECT_FALSE(l1 == l3);
  EXPECT_FALSE(l1 == l0);
  const nlohmann::json j = nlohmann::json::parse(summary);
  EXPECT_EQ(j["plant"]["name"], "realistic");
  EXPECT_EQ(j["plant"]["actuators"]["bandwidth_hz"], 25.0);
  EXPECT_EQ(j["plant"]["sensors"]["joint_velocity"]["differentiated"], true);
}

// A robot that starts over a box (a platform it is to step down from) starts on its top: the
// level-ground pose raised by the box height, feet and torso alike; off the box, the pose as it was.
TEST(PlantSession, StartsOnTheGroundUnderIt) {
  const auto start = [](const Scenario& sc) {
    drivers::InProcessBusPairs buses;
    const drivers::BusMap map = drivers::default_bus_map();
    for (int b = 0; b < map.num_buses; ++b) buses.add("can" + std::to_string(b));
    SimSession session(sc, map, buses.robot());
    return session.world().truth();
  };
  Scenario flat;
  flat.duration_s = 0.1;
  Scenario on_box = flat, beside = flat;
  on_box.plant.ground.boxes.push_back(GroundBox{{-1.0, 0.0}, {2.5, 2.0}, 0.02});  // edge 0.25 m ahead
  beside.plant.ground.boxes.push_back(GroundBox{{2.0, 0.0}, {2.0, 2.0}, 0.02});   // edge 1 m ahead
  const GroundTruth a = start(flat), b = start(on_box), c = start(beside);
  EXPECT_NEAR(b.p_W_com_m[2] - a.p_W_com_m[2], 0.02, 1e-12);
  for (int f = 0; f < 2; ++f) {
    EXPECT_NEAR(b.foot[f].p_W_m[2] - a.foot[f].p_W_m[2], 0.02, 1e-12) << f;
    EXPECT_EQ(c.foot[f].p_W_m[2], a.foot[f].p_W_m[2]) << f;
  }
  EXPECT_EQ(c.p_W_com_m, a.p_W_com_m);
}

}  // namespace
}  // namespace stride::simhost
