// stride-campaign's generator, parser and statistics (tools/campaign/campaign.h): no simulation.
#include "campaign.h"

#include <gtest/gtest.h>

#include <cmath>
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
  EXPECT_NE(refusal(minimal("\"episodes\": 2.5")).find("/episodes: expected an integer"), std::string::npos);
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
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "episode,scenario_seed,plant,planner,speed.v_des_mps,pushes.0.delay_s,pushes.0.direction_deg,"
            "pushes.0.impulse_Ns,"
            "v_des_start_mps,push_t_s,push_phase,push_support,outcome,cause,fall_time_s,t_end_s,steps,mean_"
            "speed_mps,"
            "speed_error_mps,max_com_dev_y_m");
  EXPECT_NE(csv.find(",fell,torso CoM below 0.6 m,7.2500,12.0000,0,,,0.0000\n"), std::string::npos) << csv;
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
    o.switch_phase = {0.5, 0.5};
  }
  // Episode 1 fell at 6 s (before the last change, after 10 s), episode 2 at 16 s (after it).
  outs[1].outcome = outs[2].outcome = "fell";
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
