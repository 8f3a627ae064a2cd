// Spec files: every default spec parses, carries its reasons, and typos are errors.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "stride/dp/spec.h"

using namespace stride::dp;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST(Spec, EveryDefaultSpecParsesAndExplainsItself) {
  for (const char* n :
       {"sagittal", "sagittal_fast", "coronal", "swing_x", "swing_y", "swing_z", "stand_x", "stand_y"}) {
    const std::string path = std::string(STRIDE_SPEC_DIR) + "/" + n + ".json";
    const Spec s = load_spec_file(path);
    EXPECT_NE(s.hash, 0u) << n;
    const std::string text = slurp(path);
    std::size_t whys = 0;
    for (std::size_t at = text.find("\"why\""); at != std::string::npos; at = text.find("\"why\"", at + 1))
      ++whys;
    EXPECT_GE(whys, 10u) << n << ": every choice needs its reason";
  }
  const Spec sag = load_spec_file(std::string(STRIDE_SPEC_DIR) + "/sagittal.json");
  ASSERT_EQ(sag.kind, Spec::Kind::kStance);
  EXPECT_EQ(sag.stance.v_des_mps.size(), 5u);  // 0.0-0.63; the fast sets are in sagittal_fast.json
  const Spec fast = load_spec_file(std::string(STRIDE_SPEC_DIR) + "/sagittal_fast.json");
  EXPECT_EQ(fast.stance.name, "sagittal");
  EXPECT_EQ(fast.stance.v_des_mps.size(), 3u);
  EXPECT_LE(sag.stance.v_des_mps.size() + fast.stance.v_des_mps.size(), 8u);  // kMaxSagittalTables
  EXPECT_DOUBLE_EQ(sag.stance.w_tau, 1.5e-5);
  EXPECT_DOUBLE_EQ(sag.stance.num.dt_s, 0.01);
  EXPECT_EQ(sag.stance.num.n_controls, 11);
  EXPECT_DOUBLE_EQ(sag.stance.num.fall_value, 20.0);
  EXPECT_EQ(sag.stance.c_m.n, 41);
  EXPECT_DOUBLE_EQ(sag.stance.model.mass_kg, stride::tables::kMass_kg);
}

TEST(Spec, TyposAndBadValuesAreErrors) {
  const std::string base = slurp(std::string(STRIDE_SPEC_DIR) + "/stand_x.json");
  EXPECT_NO_THROW((void)parse_spec(base));
  std::string typo = base;
  typo.replace(typo.find("\"w_pos\""), 7, "\"w_poss\"");
  EXPECT_THROW((void)parse_spec(typo), std::runtime_error);
  EXPECT_THROW((void)parse_spec("{\"kind\": \"stance\"}"), std::runtime_error);
  EXPECT_THROW((void)parse_spec("not json"), std::runtime_error);
  std::string bad_axis = base;
  bad_axis.replace(bad_axis.find("\"n\": 61"), 7, "\"n\": 1");
  EXPECT_THROW((void)parse_spec(bad_axis), std::runtime_error);
}

// Spec errors name the line, the column and the JSON pointer, like every reader's.
TEST(Spec, ErrorsNameLineColumnAndPointer) {
  const auto what = [](const std::string& text) {
    try {
      (void)parse_spec(text);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string head = "{\"kind\": \"stand\", \"name\": \"s\", \"axis\": \"x\",\n";
  const std::string grid =
      " \"grid\": {\"c_m\": {\"min\": -1, \"max\": 1, \"n\": 5}, \"cdot_mps\": {\"min\": -1, \"max\": 1, "
      "\"n\": 5}}";
  EXPECT_EQ(what(head + grid + "}"), "accepted");
  EXPECT_EQ(what(head + grid + ",\n \"cost\": {\"w_poss\": 1}}"),
            "spec:3:21: /cost/w_poss: unknown field \"w_poss\" (known: w_pos, w_tau, w_vel)");
  EXPECT_EQ(what(head + grid + ",\n \"cost\": {\"w_pos\": \"big\"}}"),
            "spec:3:20: /cost/w_pos: expected a number, got string");
  EXPECT_EQ(what(head + grid + ",\n \"cost\": {\"w_pos\": {\"value\": 1, \"whyy\": \"x\"}}}"),
            "spec:3:41: /cost/w_pos/whyy: unknown field \"whyy\" (known: value, why, comment)");
  EXPECT_EQ(what(head + " \"grid\": {\"c_m\": {\"min\": -1, \"max\": 1, \"n\": 5}}}"),
            "spec:2:10: /grid/cdot_mps: missing axis \"cdot_mps\" ({\"min\": a, \"max\": b, \"n\": k})");
  EXPECT_EQ(what("{\"kind\": \"stand\",\n ,}").rfind("spec:2:2: JSON parse error", 0), 0u);
}

TEST(Spec, HashIgnoresReasonsButNotValues) {
  const std::string base = slurp(std::string(STRIDE_SPEC_DIR) + "/stand_x.json");
  std::string why = base;
  why.replace(why.find("1 cm spacing"), 12, "one centimetre");
  EXPECT_EQ(parse_spec(base).hash, parse_spec(why).hash);
  std::string val = base;
  val.replace(val.find("\"n\": 61"), 7, "\"n\": 62");
  EXPECT_NE(parse_spec(base).hash, parse_spec(val).hash);
}
