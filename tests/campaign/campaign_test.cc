// stride-campaign's generator, parser and statistics (tools/campaign/campaign.h): no simulation.
#include "campaign.h"

#include <gtest/gtest.h>

#include "runner.h"
#include "stride/core/policy/coordinator.h"
#include "stride/firmware/core_tables.h"
#include "stride/simhost/scenario.h"

#include <cmath>
#include <fstream>
#include <set>
#include <string>

namespace cg = stride::campaign;
using nlohmann::json;

namespace {

const std::string kDir = std::string(STRIDE_SOURCE_DIR) + "/tools/campaigns";
const std::string kFw = std::string(STRIDE_SOURCE_DIR) + "/firmware/config/stride-firmware.json";

/// A campaign from text, resolved against tools/campaigns/ (so "../experiments/..." works).
bool parse(const std::string& text, cg::Campaign& c, std::string* err) {
  return cg::parse_campaign(text, "c.json", kDir, kFw, c, err);
}

std::string minimal(const std::string& extra) {
  return "{\n  \"name\": \"t\",\n  \"tune_seed\": 1,\n  \"report_seed\": 2,\n  \"episodes\": 20,\n"
         "  \"scenario\": \"../experiments/scenarios/walk_from_rest.json\"" +
         (extra.empty() ? std::string() : ",\n" + extra) + "\n}\n";
}

std::string refusal(const std::string& text) {
  cg::Campaign c;
  std::string err;
  EXPECT_FALSE(parse(text, c, &err)) << text;
  return err;
}

}  // namespace

TEST(CampaignDraws, Splitmix64KnownValues) {
  // The first two outputs of Vigna's splitmix64 generator seeded with 0 (state += golden, then mix).
  EXPECT_EQ(cg::splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(cg::splitmix64(0x9E3779B97F4A7C15ull), 0x6E789E6AA1B965F4ull);
}

TEST(CampaignDraws, CounterBasedAndIndependentOfOrder) {
  const std::uint64_t f = cg::factor_id("/pushes/0/impulse_Ns");
  EXPECT_NE(f, cg::factor_id("/pushes/0/direction_deg"));
  // Same counters, same draw, whatever was drawn before.
  const double a = cg::draw_u01(7, 41, f);
  for (int k = 0; k < 100; ++k) (void)cg::draw_u01(7, static_cast<std::uint64_t>(k), f);
  EXPECT_EQ(a, cg::draw_u01(7, 41, f));
  EXPECT_NE(a, cg::draw_u01(8, 41, f));
  EXPECT_NE(a, cg::draw_u01(7, 42, f));
  // Uniform: Pearson's chi-square over 10 bins of 20000 draws below its 0.1 % point (9 dof: 27.88).
  int bins[10] = {};
  for (std::uint64_t k = 0; k < 20000; ++k) {
    const double u = cg::draw_u01(3, k, f);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ++bins[static_cast<int>(u * 10)];
  }
  double chi2 = 0.0;
  for (int b : bins) chi2 += (b - 2000.0) * (b - 2000.0) / 2000.0;
  EXPECT_LT(chi2, 27.88);
}

TEST(CampaignStats, WilsonAgainstKnownValues) {
  // 95 % Wilson score intervals (Newcombe 1998 method 3; also python statsmodels proportion_confint
  // 'wilson').
  struct Case {
    long k, n;
    double lo, hi;
  } cases[] = {{0, 10, 0.0, 0.27753},
               {5, 10, 0.23659, 0.76341},
               {8, 10, 0.49016, 0.94332},
               {81, 100, 0.72221, 0.87485},
               {10, 10, 0.72247, 1.0}};
  for (const Case& c : cases) {
    const cg::Interval w = cg::wilson(c.k, c.n);
    EXPECT_NEAR(w.lo, c.lo, 1e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(w.hi, c.hi, 1e-5) << c.k << "/" << c.n;
  }
  const cg::Interval none = cg::wilson(0, 0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 1.0);
}

TEST(CampaignStats, GaitPhase) {
  const std::vector<double> lo = {1.0, 2.0, 3.2};
  EXPECT_EQ(cg::gait_phase(lo, 0.5), -1.0);
  EXPECT_DOUBLE_EQ(cg::gait_phase(lo, 1.25), 0.25);
  EXPECT_DOUBLE_EQ(cg::gait_phase(lo, 2.6), 0.5);
  EXPECT_NEAR(cg::gait_phase(lo, 3.8), 0.5, 1e-12);  // after the last: the last cycle's period
  EXPECT_EQ(cg::gait_phase(lo, 4.5), -1.0);
}

TEST(CampaignGenerate, DeterministicAndInRange) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/push.json", kFw, c, &err)) << err;
  cg::Episode a, b;
  ASSERT_TRUE(cg::generate(c, 99, 17, a, &err)) << err;
  ASSERT_TRUE(cg::generate(c, 99, 17, b, &err)) << err;
  EXPECT_EQ(a.scenario.dump(), b.scenario.dump());
  EXPECT_EQ(a.values, b.values);
  cg::Episode other;
  ASSERT_TRUE(cg::generate(c, 100, 17, other, &err)) << err;
  EXPECT_NE(a.scenario.dump(), other.scenario.dump());
  EXPECT_EQ(a.scenario.find("plant"), a.scenario.end()) << "an ideal campaign emits no plant section";
  std::set<double> speeds;
  for (long k = 0; k < 300; ++k) {
    cg::Episode e;
    ASSERT_TRUE(cg::generate(c, 5, k, e, &err)) << err;
    const json& p = e.scenario["pushes"][0];
    EXPECT_GE(p["impulse_Ns"].get<double>(), 10.0);
    EXPECT_LT(p["impulse_Ns"].get<double>(), 40.0);
    EXPECT_GE(p["direction_deg"].get<double>(), 0.0);
    EXPECT_LT(p["direction_deg"].get<double>(), 360.0);
    // The delay spans one gait period of the commanded speed.
    const double v = e.v_des_mps.front(), period = cg::gait_period_at(c, v);
    EXPECT_GE(p["delay_s"].get<double>(), 0.0);
    EXPECT_LT(p["delay_s"].get<double>(), period);
    EXPECT_NEAR(p["delay_s"].get<double>(), e.numeric.at("pushes.0.delay_s") * period, 1e-12);
    speeds.insert(v);
  }
  EXPECT_EQ(speeds, (std::set<double>{0.25, 0.5, 0.56, 0.63, 0.8}));
}

TEST(CampaignGenerate, SwitchesAreDistinctAndUniformOverTheCycle) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/switch.json", kFw, c, &err)) << err;
  std::set<std::pair<double, double>> pairs;
  for (long k = 0; k < 600; ++k) {
    cg::Episode e;
    ASSERT_TRUE(cg::generate(c, 11, k, e, &err)) << err;
    ASSERT_EQ(e.v_des_mps.size(), 3u);
    ASSERT_EQ(e.switch_t_s.size(), 2u);
    EXPECT_NE(e.v_des_mps[1], e.v_des_mps[2]);
    EXPECT_GE(e.switch_t_s[1], 10.0);
    EXPECT_LT(e.switch_t_s[1], 10.0 + cg::gait_period_at(c, e.v_des_mps[1]));
    EXPECT_GE(e.switch_t_s[0], 4.0);
    EXPECT_LT(e.switch_t_s[0], 4.0 + cg::gait_period_at(c, 0.56));
    EXPECT_NEAR(e.scenario["speed_window_s"][0].get<double>(), e.switch_t_s[1] + 4.0, 1e-12);
    pairs.insert({e.v_des_mps[1], e.v_des_mps[2]});
  }
  EXPECT_EQ(pairs.size(), 8u * 7u) << "every ordered pair of distinct embedded speeds is drawn";
}

TEST(CampaignGenerate, PlantSectionOnlyWhenAsked) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(parse(minimal(""), c, &err)) << err;
  cg::Episode e;
  ASSERT_TRUE(cg::generate(c, 1, 0, e, &err));
  EXPECT_FALSE(e.scenario.contains("plant"));
  EXPECT_EQ(e.plant, "ideal");
  c.plant_override = "realistic";
  ASSERT_TRUE(cg::generate(c, 1, 0, e, &err));
  EXPECT_EQ(e.scenario["plant"], json({{"profile", "realistic"}}));
  // The plant campaign's fields become a nested override (the simulator of this tree may refuse it).
  const json spec =
      json::parse(minimal("\"plant\": {\"profile\": \"realistic\", \"fields\": {\"/body/payload_kg\": "
                          "{\"uniform\": [0, 10]}, \"/ground/mu\": 0.6}}"));
  cg::Campaign p;
  p.name = "p";
  p.spec = spec;
  p.base = json::object();
  cg::Factor f;
  f.pointer = "/plant/fields/~1body~1payload_kg";
  f.column = "plant.fields.~1body~1payload_kg";
  f.lo = 0.0;
  f.hi = 10.0;
  p.factor_index[f.pointer] = 0;
  p.factors.push_back(f);
  ASSERT_TRUE(cg::generate(p, 1, 3, e, &err)) << err;
  EXPECT_EQ(e.scenario["plant"]["profile"], "realistic");
  EXPECT_EQ(e.scenario["plant"]["ground"]["mu"], 0.6);
  const double kg = e.scenario["plant"]["body"]["payload_kg"].get<double>();
  EXPECT_GE(kg, 0.0);
  EXPECT_LT(kg, 10.0);
}

TEST(CampaignParse, StrictErrorsNameLineAndPointer) {
  EXPECT_EQ(refusal(minimal("\"bogus\": 1")).substr(0, 9), "c.json:7:");
  EXPECT_NE(refusal(minimal("\"bogus\": 1")).find("/bogus: unknown field \"bogus\""), std::string::npos);
  EXPECT_NE(refusal("{\"name\": \"t\", \"report_seed\": 2, \"scenario\": {}}")
                .find("missing required field \"tune_seed\""),
            std::string::npos);
  EXPECT_NE(refusal("{\"name\": \"t\", \"tune_seed\": 3, \"report_seed\": 3, \"scenario\": \"x\"}")
                .find("/report_seed: must differ from tune_seed"),
            std::string::npos);
  EXPECT_NE(refusal(minimal("\"duration_s\": \"long\"")).find("c.json:7:15: /duration_s: expected a number"),
            std::string::npos);
  EXPECT_NE(refusal(minimal("\"duration_s\": {\"uniform\": [12, 3]}"))
                .find("/duration_s/uniform: expected low < high"),
            std::string::npos);
  EXPECT_NE(refusal(minimal("\"duration_s\": {\"uniform\": [1, 3], \"binz\": 4}"))
                .find("/duration_s/binz: unknown field"),
            std::string::npos);
  std::string fractional = minimal("");
  fractional.replace(fractional.find("\"episodes\": 20"), 14, "\"episodes\": 2.5");
  EXPECT_NE(refusal(fractional).find("/episodes: expected an integer"), std::string::npos);
  EXPECT_EQ(refusal(minimal("\"episodes\": 30")),
            "c.json:7:1: JSON duplicate key \"episodes\" (first at line 5)");
  EXPECT_NE(refusal(minimal("\"speed\": {\"v_des_mps\": 0.5, \"changes\": [{\"v_des_mps\": 0.2}]}"))
                .find("/speed/changes/0: give exactly one of \"at_s\""),
            std::string::npos);
  EXPECT_NE(
      refusal(
          minimal(
              "\"speed\": {\"v_des_mps\": 0.5, \"changes\": [{\"v_des_mps\": 0.2, \"cycle_after_s\": 3}]}"))
          .find("needs the \"gait_period_s\" table"),
      std::string::npos);
  EXPECT_NE(refusal(minimal("\"initial\": {\"knee_deg\": 3}")).find("/initial/knee_deg: unknown field"),
            std::string::npos);
  // A value the scenario parser refuses, inside a choice: named in the campaign file.
  const std::string f = minimal(
      "\"faults\": [{\"choice\": [{\"type\": \"silent\", \"t_s\": 1, \"node\": \"NOPE\"}, "
      "{\"type\": \"silent\", \"t_s\": 1, \"node\": \"NOPE\"}]}]");
  const std::string e = refusal(f);
  EXPECT_NE(e.find("c.json:7:61: /faults/0/choice/"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown node \"NOPE\""), std::string::npos) << e;
  EXPECT_NE(refusal("{\"name\": \"t\",\n \"tune_seed\": 1,, }").find("c.json:2:17: JSON parse error"),
            std::string::npos);
  EXPECT_NE(
      refusal(minimal("\"pushes\": [{\"t_s\": 1, \"impulse_Ns\": 10, \"direction_deg\": 0, \"delay_s\": "
                      "{\"gait_cycle\": [0, 1.5]}}]"))
          .find("expected fractions of a gait period in [0, 1]"),
      std::string::npos);
}

TEST(CampaignOutcome, LineRoundTripIsExact) {
  cg::Outcome o;
  o.index = 12;
  o.outcome = "tripped";
  o.cls = "safe_stop_fell";
  o.success = false;
  o.trip_time_s = 6.2425000000000002;
  o.cause = "value out of range (index 22, value 18.644)";
  o.fall_time_s = 6.5075000000000003;
  o.t_end_s = 6.62;
  o.mean_speed_mps = NAN;
  o.speed_error_mps = NAN;
  o.max_com_dev_y_m = 0.1 + 0.2;
  o.push_t_s = 5.4475;
  o.push_phase = 1.0 / 3.0;
  o.push_support = "r";
  o.switch_phase = {0.125, -1.0};
  o.steps = 15;
  cg::Outcome b;
  ASSERT_TRUE(cg::outcome_from_line(cg::outcome_to_line(o), b));
  EXPECT_EQ(b.index, 12);
  EXPECT_EQ(b.cause, o.cause);
  EXPECT_EQ(b.cls, o.cls);
  EXPECT_EQ(b.success, o.success);
  EXPECT_EQ(b.trip_time_s, o.trip_time_s);
  EXPECT_EQ(b.fall_time_s, o.fall_time_s);
  EXPECT_EQ(b.max_com_dev_y_m, o.max_com_dev_y_m);
  EXPECT_EQ(b.push_phase, o.push_phase);
  EXPECT_TRUE(std::isnan(b.speed_error_mps));
  EXPECT_EQ(b.switch_phase, o.switch_phase);
  EXPECT_FALSE(cg::outcome_from_line("{\"i\": 1}", b));
}

TEST(CampaignOutput, CsvAndSummary) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/push.json", kFw, c, &err)) << err;
  std::vector<cg::Episode> eps(4);
  std::vector<cg::Outcome> outs(4);
  for (long k = 0; k < 4; ++k) {
    ASSERT_TRUE(cg::generate(c, 1, k, eps[static_cast<std::size_t>(k)], &err));
    cg::Outcome& o = outs[static_cast<std::size_t>(k)];
    o.index = k;
    o.outcome = k == 1 ? "fell" : "survived";
    o.cls = k == 1 ? "fell" : "walking";
    o.success = k != 1;
    o.cause = k == 1 ? "torso CoM below 0.6 m" : "";
    o.fall_time_s = k == 1 ? 7.25 : -1.0;
    o.t_end_s = 12.0;
    o.mean_speed_mps = k == 1 ? NAN : 0.5;
    o.speed_error_mps = k == 1 ? NAN : -0.01;
    o.push_phase = 0.25 * static_cast<double>(k);
    o.push_t_s = 5.0;
    o.push_support = "l";
  }
  const std::string csv = cg::episodes_csv(c, eps, outs);
  EXPECT_EQ(csv, cg::episodes_csv(c, eps, outs));
  EXPECT_EQ(
      csv.substr(0, csv.find('\n')),
      "episode,scenario_seed,plant,planner,speed.v_des_mps,pushes.0.delay_s,pushes.0.direction_deg,"
      "pushes.0.impulse_Ns,"
      "v_des_start_mps,push_t_s,push_phase,push_support,outcome,class,success,cause,fall_time_s,trip_time_"
      "s,t_end_s,steps,mean_speed_mps,speed_error_mps,max_com_dev_y_m");
  EXPECT_NE(csv.find(",fell,fell,0,torso CoM below 0.6 m,7.2500,,12.0000,0,,,0.0000\n"), std::string::npos)
      << csv;
  cg::RunInfo info;
  info.seed = 1;
  info.out_dir = "D";
  info.reproduce_prefix = "build/bin/stride-campaign tools/campaigns/push.json";
  const json s = cg::summary(c, eps, outs, info);
  EXPECT_EQ(s["survived"], 3);
  EXPECT_NEAR(s["wilson95"][0].get<double>(), cg::wilson(3, 4).lo, 1e-15);
  ASSERT_EQ(s["failures"].size(), 1u);
  EXPECT_EQ(s["failures"][0]["reproduce"],
            "build/bin/stride-campaign tools/campaigns/push.json --seed 1 --episode 1 -o D/episode_1");
  EXPECT_EQ(s["failures_by_cause"][0]["cause"], "fell: torso CoM below 0.6 m");
  EXPECT_EQ(s["by_factor"]["pushes.0.impulse_Ns"].size() > 0, true);
  long n = 0;
  for (const json& b : s["by_factor"]["push_phase"]) n += b["episodes"].get<long>();
  EXPECT_EQ(n, 4);
}

TEST(CampaignOutput, SwitchRatesCountOnlyEpisodesUpAtTheChange) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/switch.json", kFw, c, &err)) << err;
  std::vector<cg::Episode> eps(3);
  std::vector<cg::Outcome> outs(3);
  for (long k = 0; k < 3; ++k) {
    ASSERT_TRUE(cg::generate(c, 1, k, eps[static_cast<std::size_t>(k)], &err));
    cg::Outcome& o = outs[static_cast<std::size_t>(k)];
    o.index = k;
    o.t_end_s = 18.0;
    o.outcome = "survived";
    o.cls = "walking";
    o.success = true;
    o.switch_phase = {0.5, 0.5};
  }
  // Episode 1 fell at 6 s (before the last change, after 10 s), episode 2 at 16 s (after it).
  outs[1].outcome = outs[2].outcome = outs[1].cls = outs[2].cls = "fell";
  outs[1].success = outs[2].success = false;
  outs[1].fall_time_s = 6.0;
  outs[2].fall_time_s = 16.0;
  EXPECT_FALSE(cg::reached(outs[1], eps[1].switch_t_s[1]));
  EXPECT_TRUE(cg::reached(outs[2], eps[2].switch_t_s[1]));
  cg::RunInfo info;
  const json s = cg::summary(c, eps, outs, info);
  EXPECT_EQ(s["failed_before_change"], json({0, 1}));
  EXPECT_EQ(s["after_last_change"]["episodes"], 2);
  EXPECT_EQ(s["after_last_change"]["survived"], 1);
  long n = 0;
  for (const json& b : s["by_factor"]["switch1_pair"]) n += b["episodes"].get<long>();
  EXPECT_EQ(n, 2);
}

TEST(CampaignSuccess, RuleParsing) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(parse(minimal(""), c, &err)) << err;
  EXPECT_EQ(c.success.kind, cg::SuccessRule::Kind::kWalking);
  EXPECT_EQ(c.success.min_speed_mps, 0.0);
  ASSERT_TRUE(parse(minimal("\"success\": {\"rule\": \"no_fall\"}"), c, &err)) << err;
  EXPECT_EQ(c.success.kind, cg::SuccessRule::Kind::kNoFall);
  ASSERT_TRUE(parse(minimal("\"success\": {\"min_speed_mps\": 1.2}"), c, &err)) << err;
  EXPECT_EQ(c.success.kind, cg::SuccessRule::Kind::kWalking);
  EXPECT_EQ(c.success.min_speed_mps, 1.2);
  EXPECT_EQ(c.success.min_speed_on("realistic"), 1.2);
  ASSERT_TRUE(parse(minimal("\"success\": {\"rule\": \"walking\", \"min_speed_mps\": {\"ideal\": 1.2, "
                            "\"realistic\": 1.0}}"),
                    c, &err))
      << err;
  EXPECT_EQ(c.success.min_speed_on("ideal"), 1.2);
  EXPECT_EQ(c.success.min_speed_on("realistic"), 1.0);
  EXPECT_EQ(c.success.min_speed_on("other"), 0.0);
  ASSERT_TRUE(
      parse(minimal("\"success\": {\"min_speed_mps\": {\"default\": 0.9, \"realistic\": 0.8}}"), c, &err))
      << err;
  EXPECT_EQ(c.success.min_speed_on("ideal"), 0.9);
  EXPECT_EQ(c.success.min_speed_on("realistic"), 0.8);
  EXPECT_NE(cg::describe(c.success).find(">= 0.9 m/s (0.8 m/s on realistic, else)"), std::string::npos)
      << cg::describe(c.success);
}

TEST(CampaignSuccess, BadRulesNameLineAndPointer) {
  // Line 7 is the "success" line of minimal(); the column is the one of the key's colon.
  std::string e = refusal(minimal("\"success\": {\"rule\": \"fly\"}"));
  EXPECT_NE(e.find("c.json:7:21: /success/rule: unknown rule \"fly\" (walking, no_fall)"), std::string::npos)
      << e;
  e = refusal(minimal("\"success\": {\"min_speed_mps\": -1.2}"));
  EXPECT_NE(e.find("c.json:7:30: /success/min_speed_mps: a minimum speed must be > 0 m/s"), std::string::npos)
      << e;
  e = refusal(minimal("\"success\": {\"min_speed_mps\": {\"realistic\": -1}}"));
  EXPECT_NE(e.find("c.json:7:44: /success/min_speed_mps/realistic: a minimum speed must be > 0 m/s"),
            std::string::npos)
      << e;
  e = refusal(minimal("\"success\": {\"min_speed_mps\": 0}"));
  EXPECT_NE(e.find("/success/min_speed_mps: a minimum speed must be > 0 m/s"), std::string::npos) << e;
  e = refusal(minimal("\"success\": {\"min_speed_mps\": \"fast\"}"));
  EXPECT_NE(e.find("c.json:7:30: /success/min_speed_mps: expected a number"), std::string::npos) << e;
  e = refusal(minimal("\"success\": {\"rule\": \"no_fall\", \"min_speed_mps\": 1.0}"));
  EXPECT_NE(e.find("/success/min_speed_mps: a minimum speed needs the rule \"walking\""), std::string::npos)
      << e;
  e = refusal(minimal("\"success\": {\"rule\": 3}"));
  EXPECT_NE(e.find("c.json:7:21: /success/rule: expected \"walking\" or \"no_fall\""), std::string::npos)
      << e;
  e = refusal(minimal("\"success\": {\"rules\": \"walking\"}"));
  EXPECT_NE(e.find("/success/rules: unknown field \"rules\""), std::string::npos) << e;
  e = refusal(minimal("\"success\": \"no_fall\""));
  EXPECT_NE(e.find("c.json:7:12: /success: expected {\"rule\""), std::string::npos) << e;
}

namespace {

/// A finished run as the runner reports it (the fields measure() reads).
stride::experiments::RunResult run_result(const std::string& mode, bool fell, double fall_s, double trip_s,
                                          double stop_s = -1.0) {
  stride::experiments::RunResult r;
  r.final_mode = mode;
  r.t_end_s = 12.0;
  r.sim.fell = fell;
  r.sim.fall_time_s = fall_s;
  r.sim.fall_reason = fell ? "torso CoM below 0.6 m" : "";
  r.sim.mean_speed_mps = 0.55;
  r.tripped = trip_s >= 0.0;
  r.trip_t_s = trip_s;
  r.trip_reason = r.tripped ? "node stale (index 3, value 0.012)" : "";
  r.controlled_stop_t_s = stop_s;
  r.controlled_stop_reason = stop_s >= 0.0 ? "node held too often (index 5, value 0.4)" : "";
  return r;
}

}  // namespace

TEST(CampaignSuccess, OutcomeClassesAndRules) {
  cg::Campaign walk, nofall, fast;
  std::string err;
  ASSERT_TRUE(parse(minimal(""), walk, &err)) << err;
  ASSERT_TRUE(parse(minimal("\"success\": {\"rule\": \"no_fall\"}"), nofall, &err)) << err;
  ASSERT_TRUE(
      parse(minimal("\"success\": {\"min_speed_mps\": {\"ideal\": 0.5, \"realistic\": 0.6}}"), fast, &err))
      << err;
  cg::Episode ep;
  ASSERT_TRUE(cg::generate(walk, 1, 0, ep, &err)) << err;
  struct Case {
    stride::experiments::RunResult r;
    const char* cls;
    const char* outcome;
    bool walk_ok, nofall_ok;
    const char* cause_has;
  } cases[] = {
      {run_result("walk", false, -1, -1), "walking", "survived", true, true, ""},
      {run_result("stand", false, -1, -1, 7.5), "standing", "stopped", false, true,
       "controlled stop: node held too often"},
      {run_result("stand", false, -1, -1), "standing", "stopped", false, true, "mode stand at the end"},
      {run_result("preflight", false, -1, -1), "not_walking", "stopped", false, false, "mode preflight"},
      {run_result("safe_stop", true, 8.0, 7.1), "safe_stop_fell", "tripped", false, false, "node stale"},
      {run_result("safe_stop", false, -1, 9.0), "safe_stop_up", "tripped", false, false, "node stale"},
      {run_result("safe_stop", false, -1, 11.5), "safe_stop", "tripped", false, false, "node stale"},
      {run_result("safe_stop", true, 8.0, 8.3, 6.0), "fell", "tripped", false, false,
       "torso CoM below 0.6 m (after a controlled stop: node held too often (index 5, value 0.4)); then "
       "tripped: node stale"},
      {run_result("walk", true, 8.0, -1), "fell", "fell", false, false, "torso CoM below 0.6 m"},
  };
  for (const Case& k : cases) {
    cg::Outcome o = cg::measure(ep, k.r);
    EXPECT_EQ(o.cls, k.cls) << k.r.final_mode;
    EXPECT_EQ(o.outcome, k.outcome) << k.cls;
    EXPECT_NE(o.cause.find(k.cause_has), std::string::npos) << k.cls << ": " << o.cause;
    EXPECT_EQ(cg::succeeded(walk, ep, o), k.walk_ok) << k.cls;
    EXPECT_EQ(cg::succeeded(nofall, ep, o), k.nofall_ok) << k.cls;
    if (k.r.tripped) {
      EXPECT_EQ(o.trip_time_s, k.r.trip_t_s);
    } else {
      EXPECT_EQ(o.trip_time_s, -1.0);
    }
  }
  // A minimum speed: per plant, over the speed window, walking only.
  cg::Outcome o = cg::measure(ep, run_result("walk", false, -1, -1));
  EXPECT_EQ(ep.plant, "ideal");
  EXPECT_TRUE(cg::succeeded(fast, ep, o));  // 0.55 >= 0.5 on ideal
  cg::Episode ep_r = ep;
  ep_r.plant = "realistic";
  EXPECT_FALSE(cg::succeeded(fast, ep_r, o));  // 0.55 < 0.6 on realistic
  o.mean_speed_mps = NAN;
  EXPECT_FALSE(cg::succeeded(fast, ep, o));
}

TEST(CampaignSuccess, SummaryShowsRuleClassesAndFailures) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(parse(minimal("\"success\": {\"rule\": \"no_fall\"}"), c, &err)) << err;
  const char* classes[] = {"walking", "standing", "standing", "safe_stop_fell", "fell"};
  std::vector<cg::Episode> eps(5);
  std::vector<cg::Outcome> outs(5);
  for (long k = 0; k < 5; ++k) {
    const auto i = static_cast<std::size_t>(k);
    ASSERT_TRUE(cg::generate(c, 1, k, eps[i], &err)) << err;
    outs[i].index = k;
    outs[i].cls = classes[k];
    outs[i].outcome = k == 0 ? "survived" : k < 3 ? "stopped" : k == 3 ? "tripped" : "fell";
    outs[i].cause = k == 1 || k == 2 ? "controlled stop: node stale (index 3, value 0.02)"
                    : k == 3         ? "joint limit (index 2, value 1.9)"
                    : k == 4         ? "torso CoM below 0.6 m"
                                     : "";
    outs[i].success = cg::succeeded(c, eps[i], outs[i]);
  }
  cg::RunInfo info;
  info.seed = 1;
  const json s = cg::summary(c, eps, outs, info);
  EXPECT_EQ(s["success_rule"]["rule"], "no_fall");
  EXPECT_EQ(s["successes"], 3);
  EXPECT_EQ(s["survived"], 3);
  EXPECT_NEAR(s["wilson95"][1].get<double>(), cg::wilson(3, 5).hi, 1e-15);
  EXPECT_EQ(s["outcome_classes"]["standing"], 2);
  EXPECT_EQ(s["outcome_classes"]["safe_stop_fell"], 1);
  EXPECT_EQ(s["outcome_classes"]["safe_stop_up"], 0);
  ASSERT_EQ(s["failures"].size(), 2u);
  ASSERT_EQ(s["failures_by_cause"].size(), 2u);
  std::set<std::string> keys;
  for (const json& g : s["failures_by_cause"]) keys.insert(g["cause"].get<std::string>());
  EXPECT_EQ(keys,
            (std::set<std::string>{"safe_stop_fell: joint limit (index 2)", "fell: torso CoM below 0.6 m"}));
  const std::string csv = cg::episodes_csv(c, eps, outs);
  EXPECT_NE(csv.find(",stopped,standing,1,\"controlled stop: node stale (index 3, value 0.02)\","),
            std::string::npos)
      << csv;
}

TEST(CampaignShipped, FaultsIsTheTarget) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/faults.json", kFw, c, &err)) << err;
  EXPECT_EQ(c.success.kind, cg::SuccessRule::Kind::kNoFall);
  std::set<std::string> kinds;
  std::set<int> burst_buses;
  for (long k = 0; k < 200; ++k) {
    cg::Episode e;
    ASSERT_TRUE(cg::generate(c, c.tune_seed, k, e, &err)) << err;
    stride::simhost::Scenario sc;
    ASSERT_TRUE(cg::episode_scenario(c, e, sc, &err)) << err;
    ASSERT_EQ(sc.faults.size(), 1u);
    const std::string kind = e.values.at("faults.0");
    kinds.insert(kind);
    const auto& f = sc.faults[0];
    if (kind == "loss_all_buses") {
      EXPECT_EQ(f.kind, stride::simhost::FaultSpec::Kind::kBus);
      EXPECT_EQ(f.bus, -1) << "every bus";
      EXPECT_EQ(f.bus_faults.loss_rate, 0.02);
      EXPECT_EQ(f.duration_s, 10.0);
      EXPECT_LE(f.t_s + f.duration_s, sc.duration_s - 1.0);
    } else if (kind == "silent_2_cycles") {
      EXPECT_EQ(f.kind, stride::simhost::FaultSpec::Kind::kNode);
      EXPECT_EQ(f.node.kind, stride::simhost::NodeFault::Kind::kSilent);
      EXPECT_NEAR(f.node.duration_s, 2 * 0.0025, 1e-12);
    } else {
      EXPECT_EQ(kind, "error_burst");
      EXPECT_GT(f.bus_faults.corrupt_rate, 0.0);
      burst_buses.insert(f.bus);
    }
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"loss_all_buses", "silent_2_cycles", "error_burst"}));
  EXPECT_EQ(burst_buses, (std::set<int>{-1, 0, 1, 2, 3}));
  // The wider mix is kept, its seeds as they were.
  cg::Campaign mix;
  ASSERT_TRUE(cg::load_campaign(kDir + "/faults_mix.json", kFw, mix, &err)) << err;
  EXPECT_EQ(mix.tune_seed, 1604u);
  EXPECT_EQ(mix.report_seed, 916004u);
  EXPECT_NE(mix.tune_seed, c.tune_seed);
}

TEST(CampaignShipped, TerrainDrawsSlopesAndBoxesThroughPlantFields) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(cg::load_campaign(kDir + "/terrain.json", kFw, c, &err)) << err;
  std::map<std::string, int> n;
  for (long k = 0; k < 200; ++k) {
    cg::Episode e;
    ASSERT_TRUE(cg::generate(c, c.tune_seed, k, e, &err)) << err;
    stride::simhost::Scenario sc;
    ASSERT_TRUE(cg::episode_scenario(c, e, sc, &err)) << err;
    const std::string kind = e.values.at("plant.fields.~1ground");
    ++n[kind];
    const auto& g = sc.plant.ground;
    EXPECT_FALSE(e.scenario["plant"]["ground"].contains("label"));
    if (kind == "slope") {
      EXPECT_TRUE(g.boxes.empty());
      EXPECT_GE(g.slope_pitch_deg, -3.0);
      EXPECT_LT(g.slope_pitch_deg, 3.0);
      EXPECT_EQ(g.slope_pitch_deg, e.numeric.at("plant.fields.~1ground.choice.0.slope_pitch_deg"));
    } else {
      ASSERT_EQ(g.boxes.size(), 1u) << kind;
      EXPECT_EQ(g.slope_pitch_deg, 0.0);
      const auto& b = g.boxes[0];
      EXPECT_EQ(b.height_m, 0.02);
      const double edge_m = b.center_xy_m[0] - 0.5 * b.size_xy_m[0];  // the step up, ahead of the start
      if (kind == "step_down") {
        EXPECT_LT(edge_m, -0.5) << "the robot starts on the platform";
        EXPECT_GE(b.center_xy_m[0] + 0.5 * b.size_xy_m[0], 1.0);
        EXPECT_LT(b.center_xy_m[0] + 0.5 * b.size_xy_m[0], 3.0);
      } else if (kind == "step_up") {
        EXPECT_GE(edge_m, 1.0);
        EXPECT_LT(edge_m, 3.0);
        EXPECT_EQ(b.center_xy_m[0], e.numeric.at("plant.fields.~1ground.choice.1.boxes.0.center_xy_m.0"));
      } else {
        EXPECT_EQ(kind, "step_up_down");
        EXPECT_EQ(b.center_xy_m[0], e.numeric.at("plant.fields.~1ground.choice.3.boxes.0.center_xy_m.0"));
        EXPECT_GE(b.size_xy_m[0], 0.8);
        EXPECT_LT(b.size_xy_m[0], 1.6);
        EXPECT_GE(edge_m, 2.0 - 0.8);
        EXPECT_LT(b.center_xy_m[0] + 0.5 * b.size_xy_m[0], 4.0);  // the step down, reached before the end
      }
    }
  }
  EXPECT_GT(n["slope"], 30);
  EXPECT_GT(n["step_up"], 30);
  EXPECT_GT(n["step_down"], 30);
  EXPECT_GT(n["step_up_down"], 30);
  // On the realistic profile the drawn ground fields apply over its own ground.
  c.plant_override = "realistic";
  cg::Episode e;
  ASSERT_TRUE(cg::generate(c, c.tune_seed, 0, e, &err)) << err;
  stride::simhost::Scenario sc;
  ASSERT_TRUE(cg::episode_scenario(c, e, sc, &err)) << err;
  EXPECT_EQ(e.scenario["plant"]["profile"], "realistic");
}

TEST(CampaignParse, PlantFieldChoiceOfObjectsIsCheckedBySimulator) {
  // A drawn box with a bad field is refused, naming the campaign's pointer.
  const std::string e = refusal(
      minimal("\"plant\": {\"fields\": {\"/ground\": {\"choice\": [{\"boxes\": [{\"center_xy_m\": [1, 0], "
              "\"size_xy_m\": [1, 1], \"height_m\": 0.02, \"colour\": 3}]}]}}}"));
  EXPECT_NE(e.find("colour"), std::string::npos) << e;
  EXPECT_NE(e.find("c.json:7:"), std::string::npos) << e;
}

TEST(CampaignSuccess, BelowTheMinimumSpeedIsAFailureGroup) {
  cg::Campaign c;
  std::string err;
  ASSERT_TRUE(parse(minimal("\"success\": {\"min_speed_mps\": 1.2}"), c, &err)) << err;
  std::vector<cg::Episode> eps(2);
  std::vector<cg::Outcome> outs(2);
  for (long k = 0; k < 2; ++k) {
    const auto i = static_cast<std::size_t>(k);
    ASSERT_TRUE(cg::generate(c, 1, k, eps[i], &err)) << err;
    outs[i].index = k;
    outs[i].outcome = "survived";
    outs[i].cls = "walking";
    outs[i].mean_speed_mps = k == 0 ? 1.25 : 1.1;
    outs[i].success = cg::succeeded(c, eps[i], outs[i]);
  }
  EXPECT_TRUE(outs[0].success);
  EXPECT_FALSE(outs[1].success);
  cg::RunInfo info;
  const json s = cg::summary(c, eps, outs, info);
  EXPECT_EQ(s["successes"], 1);
  EXPECT_EQ(s["success_rule"]["min_speed_mps"], 1.2);
  EXPECT_EQ(s["outcome_classes"]["walking"], 2);
  ASSERT_EQ(s["failures_by_cause"].size(), 1u);
  EXPECT_EQ(s["failures_by_cause"][0]["cause"], "walking: below the minimum speed");
  EXPECT_EQ(s["failures"][0]["mean_speed_mps"], 1.1);
}

// The campaign's episodes run on tables built with its firmware configuration's coordinator
// section, as the firmware builds them, not with the default coordinator.
TEST(CampaignTables, BuiltWithTheConfigurationsCoordinator) {
  std::ifstream in(kFw);
  json doc = json::parse(in);
  doc["coordinator"] = {{"terminal_start_s", 0.05}};
  const std::string path = ::testing::TempDir() + "campaign_tables_fw.json";
  std::ofstream(path) << doc.dump(2) << "\n";
  std::string err;
  const auto patched = cg::campaign_tables(path, &err);
  ASSERT_TRUE(patched) << err;
  EXPECT_TRUE(patched->walking_ready) << patched->check.note;
  EXPECT_DOUBLE_EQ(patched->coordinator.config().terminal_swing.start_s, 0.05);
  const auto shipped = cg::campaign_tables(kFw, &err);
  ASSERT_TRUE(shipped) << err;
  EXPECT_DOUBLE_EQ(shipped->coordinator.config().terminal_swing.start_s,
                   stride::core::policy::CoordinatorConfig{}.terminal_swing.start_s);
  EXPECT_NE(stride::core::policy::CoordinatorConfig{}.terminal_swing.start_s, 0.05);

  doc["coordinator"] = {{"terminal_start_s", "soon"}};
  std::ofstream(path) << doc.dump(2) << "\n";
  EXPECT_FALSE(cg::campaign_tables(path, &err));
  EXPECT_NE(err.find("/coordinator/terminal_start_s"), std::string::npos) << err;
}
