// The strict JSON reader: typed, range-checked fields, unknown keys refused, missing
// required keys named, every error with line and column of the value (or of the
// parent object for a missing key), declaration tables and their reference.
#include "stride/drivers/json_reader.h"

#include <gtest/gtest.h>

#include <string>

namespace jr = stride::jsonr;

namespace {

struct Gains {
  double kp_Nm_per_rad = 10.0;
  float kd_Nms_per_rad = 1.0f;
  int iterations = 4;
  bool enabled = false;
  std::string name = "a";
  std::array<double, 3> offset_m{0.0, 0.0, 0.2};
  enum class Mode { kFast, kSlow } mode = Mode::kFast;
  std::int64_t period_ns = 2'500'000;
};

const jr::Params<Gains>& gains_params() {
  using G = Gains;
  static const jr::Params<G> t = {
      jr::number<G>(
          "kp_Nm_per_rad", [](G & g) -> auto& { return g.kp_Nm_per_rad; }, 0.0, 100.0, "N m/rad",
          "stiffness"),
      jr::number<G>(
          "kd_Nms_per_rad", [](G & g) -> auto& { return g.kd_Nms_per_rad; }, 0.0, 10.0, "N m s/rad", "a | b"),
      jr::integer<G>(
          "iterations", [](G & g) -> auto& { return g.iterations; }, 1, 10, "", "count")
          .required(),
      jr::boolean<G>(
          "enabled", [](G & g) -> auto& { return g.enabled; }, "on"),
      jr::text<G>(
          "name", [](G & g) -> auto& { return g.name; }, "label"),
      jr::vector<G>(
          "offset_m", [](G & g) -> auto& { return g.offset_m; }, -1.0, 1.0, "m", "where"),
      jr::choice<G>(
          "mode", [](G & g) -> auto& { return g.mode; }, {{"fast", G::Mode::kFast}, {"slow", G::Mode::kSlow}},
          "how"),
      jr::scaled<G>(
          "period_ms", [](const G& g) { return static_cast<double>(g.period_ns) / 1e6; },
          [](G& g, double ms) { g.period_ns = static_cast<std::int64_t>(ms * 1e6); }, 0.5, 10.0, false, "ms",
          "period", 5.0),
  };
  return t;
}

// Reads `text` with the table; "" on success, else the formatted error.
std::string read(const std::string& text, Gains& g) {
  jr::json root;
  std::string err;
  if (!jr::parse_text(text, "g.json", root, &err)) return err;
  try {
    jr::Object o(root, "", {"_comment*"});
    jr::Object s = o.child("gains");
    jr::read_params(s, gains_params(), g);
    s.done();
    o.done();
  } catch (const jr::FieldError& fe) {
    return jr::format(text, "g.json", fe);
  }
  return "";
}

}  // namespace

TEST(JsonReader, ReadsEveryTypeAndKeepsOrAppliesDefaults) {
  Gains g;
  const std::string e = read(
      "{\"_comment\": \"x\", \"gains\": {\"kp_Nm_per_rad\": 50, \"kd_Nms_per_rad\": 2.5, \"iterations\": 7, "
      "\"enabled\": true, \"name\": \"b\", \"offset_m\": [0.1, -0.2, 0.3], \"mode\": \"slow\", "
      "\"_comment_2\": 1}}",
      g);
  ASSERT_EQ(e, "");
  EXPECT_DOUBLE_EQ(g.kp_Nm_per_rad, 50.0);
  EXPECT_FLOAT_EQ(g.kd_Nms_per_rad, 2.5f);
  EXPECT_EQ(g.iterations, 7);
  EXPECT_TRUE(g.enabled);
  EXPECT_EQ(g.name, "b");
  EXPECT_DOUBLE_EQ(g.offset_m[1], -0.2);
  EXPECT_EQ(g.mode, Gains::Mode::kSlow);
  EXPECT_EQ(g.period_ns, 5'000'000);  // absent: the declared default (5 ms), not the struct's

  Gains h;
  ASSERT_EQ(read("{\"gains\": {\"iterations\": 1, \"period_ms\": 1.25}}", h), "");
  EXPECT_DOUBLE_EQ(h.kp_Nm_per_rad, 10.0);  // absent without a declared default: the struct's
  EXPECT_EQ(h.period_ns, 1'250'000);
}

TEST(JsonReader, UnknownKeyNamesTheKnownOnesWithLineAndColumn) {
  Gains g;
  EXPECT_EQ(
      read("{\"gains\": {\n  \"iterations\": 1,\n  \"kp_Nm_per_radd\": 3\n}}", g),
      "g.json:3:21: /gains/kp_Nm_per_radd: unknown field \"kp_Nm_per_radd\" (known: enabled, iterations, "
      "kd_Nms_per_rad, kp_Nm_per_rad, mode, name, offset_m, period_ms)");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1},\n \"extra\": 1}", g),
            "g.json:2:11: /extra: unknown field \"extra\" (known: gains)");
}

TEST(JsonReader, WrongTypeOutOfRangeAndMissing) {
  Gains g;
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1,\n   \"kp_Nm_per_rad\": \"stiff\"}}", g),
            "g.json:2:21: /gains/kp_Nm_per_rad: expected a number, got string");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 2.5}}", g),
            "g.json:1:26: /gains/iterations: expected an integer, got number");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1, \"enabled\": 1}}", g),
            "g.json:1:40: /gains/enabled: expected true or false, got number");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 11}}", g),
            "g.json:1:26: /gains/iterations: value 11 out of range [1, 10]");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1,\n\n \"kp_Nm_per_rad\": 100.5}}", g),
            "g.json:3:19: /gains/kp_Nm_per_rad: value 100.5 out of range [0, 100]");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1, \"offset_m\": [0, 2, 0]}}", g),
            "g.json:1:45: /gains/offset_m/1: value 2 out of range [-1, 1]");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1, \"offset_m\": [0, 0]}}", g),
            "g.json:1:41: /gains/offset_m: expected an array of 3 numbers");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1, \"mode\": \"medium\"}}", g),
            "g.json:1:37: /gains/mode: unknown value \"medium\" (one of: fast, slow)");
  // Missing: the parent object's position.
  EXPECT_EQ(read("{\n  \"gains\": {\"enabled\": true}}", g),
            "g.json:2:12: /gains/iterations: missing required field \"iterations\"");
  EXPECT_EQ(read("{\"gains\": [1]}", g), "g.json:1:11: /gains: expected an object, got array");
  // Huge integers are out of range, not undefined.
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 18446744073709551615}}", g),
            "g.json:1:26: /gains/iterations: value 18446744073709551615 out of range [1, 10]");
}

TEST(JsonReader, SyntaxErrorHasLineAndColumn) {
  Gains g;
  const std::string e = read("{\"gains\": {\n  \"iterations\": 1,,\n}}", g);
  EXPECT_EQ(e.rfind("g.json:2:19: JSON parse error", 0), 0u) << e;
}

// A key given twice in one object is refused at its second occurrence, whatever the
// nesting; the same key in two different objects is not a duplicate.
TEST(JsonReader, DuplicateKeyIsRefusedWithBothLines) {
  Gains g;
  EXPECT_EQ(read("{\"gains\": {\n  \"iterations\": 1,\n  \"iterations\": 2}}", g),
            "g.json:3:3: JSON duplicate key \"iterations\" (first at line 2)");
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1},\n \"gains\": {\"iterations\": 2}}", g),
            "g.json:2:2: JSON duplicate key \"gains\" (first at line 1)");
  // The same text after decoding: "\u0069terations" is "iterations".
  EXPECT_EQ(read("{\"gains\": {\"iterations\": 1, \"\\u0069terations\": 2}}", g),
            "g.json:1:29: JSON duplicate key \"iterations\" (first at line 1)");
  jr::json root;
  std::string err;
  EXPECT_TRUE(jr::parse_text("{\"a\": {\"x\": 1}, \"b\": {\"x\": 2}, \"c\": [{\"x\": 3}, {\"x\": 4}]}",
                             "g.json", root, &err))
      << err;
  EXPECT_EQ(root["c"][1]["x"], 4);
}

// A number beyond a double's range is a parse error with its position, not an exception
// out of the reader (found by the bus-map fuzzer).
TEST(JsonReader, NumberOverflowIsAParseErrorWithLineAndColumn) {
  Gains g;
  const std::string e = read("{\"gains\": {\n  \"iterations\": 1e999999}}", g);
  EXPECT_EQ(e, "g.json:2:17: JSON parse error: number overflow parsing '1e999999'") << e;
}

TEST(JsonReader, PointerEscapesAndKeysWithSlashes) {
  jr::json root = jr::json::parse("{\"a/b\": {\"x\": 1}}");
  jr::Object o(root, "");
  jr::Object a = o.child("a/b");
  EXPECT_EQ(a.ptr("x"), "/a~1b/x");
  try {
    (void)a.integer("x", 2, 3);
    FAIL() << "no error";
  } catch (const jr::FieldError& fe) {
    EXPECT_EQ(jr::format("{\"a/b\": {\"x\": 1}}", "f", fe), "f:1:15: /a~1b/x: value 1 out of range [2, 3]");
  }
}

TEST(JsonReader, ReferenceMarkdownFromTheTable) {
  const std::string md = jr::reference_markdown(gains_params(), "gains.");
  EXPECT_NE(md.find("| `gains.kp_Nm_per_rad` | number | 10 | [0, 100] | N m/rad | stiffness |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `gains.kd_Nms_per_rad` | number | 1 | [0, 10] | N m s/rad | a \\| b |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `gains.iterations` | integer | required | [1, 10] |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `gains.mode` | \"fast\" or \"slow\" | \"fast\" |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `gains.offset_m` | [3 numbers] | [0, 0, 0.2] | [-1, 1] | m |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| `gains.period_ms` | number | 5 | [0.5, 10] | ms |"), std::string::npos) << md;
}
