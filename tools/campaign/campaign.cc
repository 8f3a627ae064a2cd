#include "campaign.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "runner.h"
#include "stride/drivers/json_position.h"
#include "stride/drivers/json_reader.h"
#include "stride/firmware/config.h"
#include "stride/firmware/core_tables.h"

namespace stride::campaign {

using nlohmann::json;
namespace ex = stride::experiments;
namespace sh = stride::simhost;

// ---- draws ----

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t factor_id(std::string_view pointer) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (const char ch : pointer) {
    h ^= static_cast<unsigned char>(ch);
    h *= 0x100000001B3ull;
  }
  return h;
}

std::uint64_t draw_bits(std::uint64_t seed, std::uint64_t episode, std::uint64_t factor, std::uint64_t k) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ episode);
  h = splitmix64(h ^ factor);
  return splitmix64(h ^ k);
}

double draw_u01(std::uint64_t seed, std::uint64_t episode, std::uint64_t factor, std::uint64_t k) {
  return static_cast<double>(draw_bits(seed, episode, factor, k) >> 11) * 0x1.0p-53;
}

Interval wilson(long k, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = z * z;
  const double den = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / den;
  const double half = z / den * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  // At k = 0 and k = n the bound is exactly 0 / 1 (rounding would leave it a hair inside).
  return {k == 0 ? 0.0 : std::max(0.0, centre - half), k == n ? 1.0 : std::min(1.0, centre + half)};
}

double gait_period_at(const Campaign& c, double v) {
  const auto& t = c.gait_period_s;
  if (t.empty()) return 1.0;
  if (v <= t.front().first) return t.front().second;
  if (v >= t.back().first) return t.back().second;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (v <= t[i].first) {
      const double a = (v - t[i - 1].first) / (t[i].first - t[i - 1].first);
      return t[i - 1].second + a * (t[i].second - t[i - 1].second);
    }
  return t.back().second;
}

double gait_phase(const std::vector<double>& lo, double t) {
  if (lo.empty() || t < lo.front()) return -1.0;
  std::size_t i = 0;
  while (i + 1 < lo.size() && lo[i + 1] <= t) ++i;
  double period = 0.0;
  if (i + 1 < lo.size())
    period = lo[i + 1] - lo[i];
  else if (i > 0)
    period = lo[i] - lo[i - 1];  // the last cycle: the one before it
  if (period <= 0.0) return -1.0;
  const double ph = (t - lo[i]) / period;
  return ph < 1.0 ? ph : -1.0;
}

// ---- parsing ----

namespace {

using stride::jsonr::check_keys;
using stride::jsonr::fail;
using stride::jsonr::FieldError;

const char* const kDistKinds[] = {"uniform", "int_uniform", "choice", "gait_cycle"};
const char* const kDistKeys[] = {"uniform", "int_uniform", "choice",       "gait_cycle",
                                 "bins",    "distinct",    "periodic_deg", "comment"};

bool is_dist(const json& v) {
  if (!v.is_object()) return false;
  int kinds = 0;
  for (const char* k : kDistKinds) kinds += v.contains(k) ? 1 : 0;
  return kinds > 0;
}

std::string column_of(const std::string& ptr) {
  std::string s = ptr.substr(ptr.empty() ? 0 : 1);
  std::replace(s.begin(), s.end(), '/', '.');
  // "faults.0.choice" -> "faults.0"; nested alternatives keep their index.
  const std::string tail = ".choice";
  if (s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0)
    s.resize(s.size() - tail.size());
  return s;
}

double num(const json& v, const std::string& ptr, double lo = -1e300, double hi = 1e300) {
  return stride::jsonr::number_at(v, ptr, lo, hi);
}

std::uint64_t seed_of(const json& v, const std::string& ptr) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
    fail(ptr, "expected a non-negative integer");
  return v.get<std::uint64_t>();
}

std::string label_of(const json& v, std::size_t k) {
  if (v.is_null()) return "none";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number() || v.is_boolean()) return v.dump();
  if (v.is_object() && v.contains("label") && v["label"].is_string()) return v["label"].get<std::string>();
  return "#" + std::to_string(k);
}

/// What may be random where: kNumber (a numeric field), kAny (also strings and whole
/// objects: choice only), kNone.
enum class Allow { kNumber, kAny, kNone };

class Loader {
 public:
  explicit Loader(Campaign& c) : c_(c) {}

  /// Registers every distribution in `v` (a template value at `ptr`) and checks it.
  void collect(const json& v, const std::string& ptr, Allow allow, bool gait_cycle_ok) {
    if (is_dist(v)) {
      if (allow == Allow::kNone) fail(ptr, "a fixed value is expected here, not a distribution");
      add(v, ptr, allow, gait_cycle_ok);
      return;
    }
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end(); ++it)
        collect(it.value(), ptr + "/" + it.key(), allow, gait_cycle_ok);
    } else if (v.is_array()) {
      for (std::size_t i = 0; i < v.size(); ++i)
        collect(v[i], ptr + "/" + std::to_string(i), allow, gait_cycle_ok);
    }
  }

  void add(const json& v, const std::string& ptr, Allow allow, bool gait_cycle_ok) {
    check_keys(
        v, ptr,
        {"uniform", "int_uniform", "choice", "gait_cycle", "bins", "distinct", "periodic_deg", "comment"});
    int kinds = 0;
    for (const char* k : kDistKinds) kinds += v.contains(k) ? 1 : 0;
    if (kinds != 1) fail(ptr, "give exactly one of \"uniform\", \"int_uniform\", \"choice\", \"gait_cycle\"");
    Factor f;
    f.pointer = ptr;
    f.column = column_of(ptr);
    auto range = [&](const char* key, bool integer) {
      const json& a = v[key];
      const std::string p = ptr + "/" + key;
      if (!a.is_array() || a.size() != 2) fail(p, "expected [low, high]");
      if (integer && (!a[0].is_number_integer() || !a[1].is_number_integer()))
        fail(p, "expected two integers");
      f.lo = num(a[0], p + "/0");
      f.hi = num(a[1], p + "/1");
      if (integer ? f.hi < f.lo : !(f.hi > f.lo))
        fail(p, integer ? "expected low <= high" : "expected low < high");
    };
    if (v.contains("uniform")) {
      f.kind = Factor::Kind::kUniform;
      range("uniform", false);
    } else if (v.contains("int_uniform")) {
      f.kind = Factor::Kind::kIntUniform;
      range("int_uniform", true);
    } else if (v.contains("gait_cycle")) {
      if (!gait_cycle_ok) fail(ptr + "/gait_cycle", "a gait-cycle draw is allowed only for a push's delay_s");
      f.kind = Factor::Kind::kGaitCycle;
      range("gait_cycle", false);
      if (f.lo < 0.0 || f.hi > 1.0)
        fail(ptr + "/gait_cycle", "expected fractions of a gait period in [0, 1]");
      uses_gait_cycle_ = true;
    } else {
      f.kind = Factor::Kind::kChoice;
      const json& a = v["choice"];
      if (!a.is_array() || a.empty()) fail(ptr + "/choice", "expected a non-empty array");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = ptr + "/choice/" + std::to_string(i);
        if (allow == Allow::kNumber && !a[i].is_number()) fail(p, "expected a number");
        if (is_dist(a[i])) fail(p, "a choice of distributions: put the distribution inside an object");
        f.choices.push_back(a[i]);
        f.labels.push_back(label_of(a[i], i));
        // Alternatives are templates themselves (e.g. one fault among several).
        if (a[i].is_object()) collect(a[i], p, allow, gait_cycle_ok);
      }
    }
    if (v.contains("bins")) {
      if (f.kind != Factor::Kind::kUniform && f.kind != Factor::Kind::kGaitCycle)
        fail(ptr + "/bins", "bins are for uniform draws");
      f.bins = static_cast<int>(num(v["bins"], ptr + "/bins", 1, 100));
    }
    if (v.contains("distinct")) {
      if (!v["distinct"].is_boolean()) fail(ptr + "/distinct", "expected true or false");
      f.distinct_from_previous = v["distinct"].get<bool>();
    }
    if (v.contains("periodic_deg")) {
      if (!v["periodic_deg"].is_boolean()) fail(ptr + "/periodic_deg", "expected true or false");
      f.periodic = v["periodic_deg"].get<bool>() ? 360.0 : 0.0;
    }
    c_.factor_index[ptr] = c_.factors.size();
    c_.factors.push_back(std::move(f));
  }

  bool uses_gait_cycle_ = false;

 private:
  Campaign& c_;
};

/// A minimum speed: > 0 and at most 3 m/s.
double min_speed_at(const json& v, const std::string& ptr) {
  const double x = num(v, ptr, -1e300, 3.0);
  if (!(x > 0.0)) fail(ptr, "a minimum speed must be > 0 m/s (omit it for none)");
  return x;
}

void parse_success(const json& v, SuccessRule& r) {
  if (!v.is_object())
    fail("/success", "expected {\"rule\": \"walking\" or \"no_fall\", \"min_speed_mps\": ...}");
  check_keys(v, "/success", {"rule", "min_speed_mps", "comment"});
  if (v.contains("comment") && !v["comment"].is_string()) fail("/success/comment", "expected a string");
  if (v.contains("rule")) {
    if (!v["rule"].is_string()) fail("/success/rule", "expected \"walking\" or \"no_fall\"");
    const std::string k = v["rule"].get<std::string>();
    if (k == "walking")
      r.kind = SuccessRule::Kind::kWalking;
    else if (k == "no_fall")
      r.kind = SuccessRule::Kind::kNoFall;
    else
      fail("/success/rule", "unknown rule \"" + k + "\" (walking, no_fall)");
  }
  if (v.contains("min_speed_mps")) {
    const std::string p = "/success/min_speed_mps";
    if (r.kind != SuccessRule::Kind::kWalking)
      fail(p, "a minimum speed needs the rule \"walking\" (a robot that stopped has no walking speed)");
    const json& m = v["min_speed_mps"];
    if (m.is_object()) {
      if (m.empty()) fail(p, "expected a speed or {\"PLANT\": speed, ...}");
      for (auto it = m.begin(); it != m.end(); ++it) {
        if (it.key() == "comment") continue;
        r.min_speed_by_plant_mps[it.key()] =
            min_speed_at(it.value(), p + "/" + stride::json_position::escape_pointer_token(it.key()));
      }
      const auto d = r.min_speed_by_plant_mps.find("default");
      if (d != r.min_speed_by_plant_mps.end()) {
        r.min_speed_mps = d->second;
        r.min_speed_by_plant_mps.erase(d);
      }
    } else {
      r.min_speed_mps = min_speed_at(m, p);
    }
  }
}

void parse_root(const json& root, const std::string& dir, const std::string& default_firmware, Campaign& c) {
  check_keys(root, "",
             {"name", "comment", "tune_seed", "report_seed", "episodes", "scenario", "firmware",
              "gait_period_s", "duration_s", "initial", "speed", "pushes", "faults", "plant",
              "speed_window_s", "speed_window_after_last_change_s", "success"});
  if (!root.contains("name") || !root["name"].is_string() || root["name"].get<std::string>().empty())
    fail(root.contains("name") ? "/name" : "", "missing or empty \"name\" (a string)");
  c.name = root["name"].get<std::string>();
  for (const char* k : {"tune_seed", "report_seed"}) {
    if (!root.contains(k)) fail("", std::string("missing required field \"") + k + "\"");
  }
  c.tune_seed = seed_of(root["tune_seed"], "/tune_seed");
  c.report_seed = seed_of(root["report_seed"], "/report_seed");
  if (c.tune_seed == c.report_seed)
    fail("/report_seed", "must differ from tune_seed (nothing is tuned on it)");
  if (root.contains("episodes")) {
    if (!root["episodes"].is_number_integer()) fail("/episodes", "expected an integer");
    c.episodes = static_cast<int>(num(root["episodes"], "/episodes", 1, 1e7));
  }
  if (root.contains("comment") && !root["comment"].is_string()) fail("/comment", "expected a string");

  // The base scenario: a file (relative to the campaign) or inline.
  if (!root.contains("scenario")) fail("", "missing required field \"scenario\" (a file or an object)");
  const json& s = root["scenario"];
  if (s.is_string()) {
    std::filesystem::path p = s.get<std::string>();
    if (p.is_relative()) p = std::filesystem::path(dir) / p;
    std::ifstream in(p);
    if (!in) fail("/scenario", "cannot open " + p.string());
    std::stringstream ss;
    ss << in.rdbuf();
    sh::Scenario probe;
    std::string err;
    if (!sh::parse_scenario(ss.str(), p.string(), probe, &err)) fail("/scenario", err);
    c.base = json::parse(ss.str());
  } else if (s.is_object()) {
    c.base = s;
    sh::Scenario probe;
    std::string err;
    if (!sh::parse_scenario(s.dump(), "inline scenario", probe, &err)) fail("/scenario", err);
  } else {
    fail("/scenario", "expected a scenario file name or a scenario object");
  }

  c.firmware_config = default_firmware;
  if (root.contains("firmware")) {
    const json& f = root["firmware"];
    check_keys(f, "/firmware", {"config", "stand", "patch", "comment"});
    if (f.contains("config")) {
      if (!f["config"].is_string()) fail("/firmware/config", "expected a file name");
      std::filesystem::path p = f["config"].get<std::string>();
      if (p.is_relative()) p = std::filesystem::path(dir) / p;
      if (!std::filesystem::exists(p)) fail("/firmware/config", "no such file: " + p.string());
      c.firmware_config = p.string();
    }
    if (f.contains("stand")) {
      if (!f["stand"].is_string()) fail("/firmware/stand", "expected policy, core-pd or posture");
      c.stand = f["stand"].get<std::string>();
      if (c.stand != "policy" && c.stand != "core-pd" && c.stand != "posture")
        fail("/firmware/stand", "unknown stand controller \"" + c.stand + "\" (policy, core-pd, posture)");
    }
    if (f.contains("patch")) {
      if (!f["patch"].is_object()) fail("/firmware/patch", "expected an object (a JSON merge patch)");
      c.firmware_patch = f["patch"];
    }
  }

  Loader ld(c);
  if (root.contains("gait_period_s")) {
    const json& g = root["gait_period_s"];
    if (!g.is_array() || g.empty()) fail("/gait_period_s", "expected [[v_des_mps, period_s], ...]");
    for (std::size_t i = 0; i < g.size(); ++i) {
      const std::string p = "/gait_period_s/" + std::to_string(i);
      if (!g[i].is_array() || g[i].size() != 2) fail(p, "expected [v_des_mps, period_s]");
      const double v = num(g[i][0], p + "/0", -2.0, 3.0), t = num(g[i][1], p + "/1", 0.05, 10.0);
      if (!c.gait_period_s.empty() && v <= c.gait_period_s.back().first)
        fail(p + "/0", "speeds must increase");
      c.gait_period_s.push_back({v, t});
    }
  }
  if (root.contains("duration_s")) {
    ld.collect(root["duration_s"], "/duration_s", Allow::kNumber, false);
    if (!is_dist(root["duration_s"])) num(root["duration_s"], "/duration_s", 0.0, 1e6);
  }
  if (root.contains("initial")) {
    check_keys(root["initial"], "/initial",
               {"knee_rad", "p_xy_m", "v_W_mps", "hold_until_torque", "hold_max_s"});
    ld.collect(root["initial"], "/initial", Allow::kNumber, false);
  }
  if (root.contains("speed")) {
    const json& sp = root["speed"];
    check_keys(sp, "/speed", {"start_s", "v_des_mps", "changes", "comment"});
    if (sp.contains("start_s")) num(sp["start_s"], "/speed/start_s", 0.0, 1e6);
    if (!sp.contains("v_des_mps")) fail("/speed", "missing required field \"v_des_mps\"");
    ld.collect(sp["v_des_mps"], "/speed/v_des_mps", Allow::kNumber, false);
    if (!is_dist(sp["v_des_mps"])) num(sp["v_des_mps"], "/speed/v_des_mps", -2.0, 3.0);
    if (sp.contains("changes")) {
      if (!sp["changes"].is_array()) fail("/speed/changes", "expected an array");
      for (std::size_t i = 0; i < sp["changes"].size(); ++i) {
        const std::string p = "/speed/changes/" + std::to_string(i);
        const json& ch = sp["changes"][i];
        check_keys(ch, p, {"v_des_mps", "at_s", "cycle_after_s", "comment"});
        if (!ch.contains("v_des_mps")) fail(p, "missing required field \"v_des_mps\"");
        ld.collect(ch["v_des_mps"], p + "/v_des_mps", Allow::kNumber, false);
        if (!is_dist(ch["v_des_mps"])) num(ch["v_des_mps"], p + "/v_des_mps", -2.0, 3.0);
        if (ch.contains("at_s") == ch.contains("cycle_after_s"))
          fail(p,
               "give exactly one of \"at_s\" (a time or a distribution) or \"cycle_after_s\" (uniform over "
               "the "
               "gait cycle after this time)");
        if (ch.contains("at_s")) {
          ld.collect(ch["at_s"], p + "/at_s", Allow::kNumber, false);
          if (!is_dist(ch["at_s"])) num(ch["at_s"], p + "/at_s", 0.0, 1e6);
        } else {
          num(ch["cycle_after_s"], p + "/cycle_after_s", 0.0, 1e6);
          // The instant: cycle_after_s + u * (the gait period of the speed before it), u in [0, 1).
          Factor f;
          f.pointer = p + "/cycle_after_s";
          f.column = column_of(f.pointer);
          f.kind = Factor::Kind::kGaitCycle;
          f.lo = 0.0;
          f.hi = 1.0;
          c.factor_index[f.pointer] = c.factors.size();
          c.factors.push_back(f);
          ld.uses_gait_cycle_ = true;
        }
      }
    }
  }
  for (const char* key : {"pushes", "faults"}) {
    if (!root.contains(key)) continue;
    const std::string p = std::string("/") + key;
    if (!root[key].is_array()) fail(p, "expected an array");
    // Each item: a scenario push / fault whose fields may be distributions, or a choice
    // among several of them (null: none).
    ld.collect(root[key], p, Allow::kAny, std::string(key) == "pushes");
    for (std::size_t i = 0; i < root[key].size(); ++i) {
      const json& it = root[key][i];
      const std::string pi = p + "/" + std::to_string(i);
      if (is_dist(it)) {
        const Factor& f = c.factors[c.factor_index.at(pi)];
        if (f.kind != Factor::Kind::kChoice)
          fail(pi, "an item is a push/fault object or a choice among them");
        for (std::size_t k = 0; k < f.choices.size(); ++k)
          if (!f.choices[k].is_object() && !f.choices[k].is_null())
            fail(pi + "/choice/" + std::to_string(k), "expected an object or null");
      } else if (!it.is_object()) {
        fail(pi, "expected an object");
      }
    }
  }
  if (root.contains("plant")) {
    const json& pl = root["plant"];
    check_keys(pl, "/plant", {"profile", "fields", "comment"});
    if (pl.contains("profile")) {
      if (is_dist(pl["profile"])) {
        ld.collect(pl["profile"], "/plant/profile", Allow::kAny, false);
        for (const json& ch : c.factors.back().choices)
          if (!ch.is_string()) fail("/plant/profile", "a choice of profile names (strings)");
        if (c.factors.back().kind != Factor::Kind::kChoice)
          fail("/plant/profile", "a profile is a choice of names");
      } else if (!pl["profile"].is_string()) {
        fail("/plant/profile", "expected a profile name or file");
      }
    }
    if (pl.contains("fields")) {
      const json& fl = pl["fields"];
      if (!fl.is_object()) fail("/plant/fields", "expected {\"/json/pointer\": value or distribution, ...}");
      for (auto it = fl.begin(); it != fl.end(); ++it) {
        const std::string key = it.key();
        json::json_pointer jp;
        try {
          jp = json::json_pointer(key);
        } catch (const json::exception&) {
          fail("/plant/fields",
               "\"" + key + "\" is not a JSON pointer into the plant (e.g. /body/payload_kg)");
        }
        if (key.empty()) fail("/plant/fields", "an empty pointer");
        // The factor's pointer in the campaign file escapes '/' in the key (RFC 6901). A field
        // may be a choice of whole values (strings, objects such as a set of ground fields).
        ld.collect(it.value(), "/plant/fields/" + stride::json_position::escape_pointer_token(key),
                   Allow::kAny, false);
      }
    }
  }
  if (root.contains("speed_window_s") && root.contains("speed_window_after_last_change_s"))
    fail("/speed_window_s", "give one of speed_window_s and speed_window_after_last_change_s");
  if (root.contains("speed_window_s")) {
    const json& w = root["speed_window_s"];
    if (!w.is_array() || w.size() != 2) fail("/speed_window_s", "expected [from_s, to_s]");
    num(w[0], "/speed_window_s/0", 0.0, 1e6);
    num(w[1], "/speed_window_s/1", 0.0, 1e6);
  }
  if (root.contains("speed_window_after_last_change_s"))
    num(root["speed_window_after_last_change_s"], "/speed_window_after_last_change_s", 0.0, 1e6);
  if (root.contains("success")) parse_success(root["success"], c.success);
  if (ld.uses_gait_cycle_ && c.gait_period_s.empty())
    fail("", "a gait-cycle draw needs the \"gait_period_s\" table ([[v_des_mps, period_s], ...])");
  c.spec = root;
}

// ---- generation ----

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

class Gen {
 public:
  Gen(const Campaign& c, std::uint64_t seed, long index, Episode& ep)
      : c_(c), seed_(seed), index_(index), ep_(ep) {}

  const Factor& factor(const std::string& ptr) const { return c_.factors.at(c_.factor_index.at(ptr)); }
  double u(const Factor& f, std::uint64_t k = 0) const {
    return draw_u01(seed_, static_cast<std::uint64_t>(index_), factor_id(f.pointer), k);
  }

  /// Draws the distribution at `ptr` (prev: the value it must differ from, for "distinct").
  json draw(const std::string& ptr, double period_s, const json* prev = nullptr) {
    const Factor& f = factor(ptr);
    switch (f.kind) {
      case Factor::Kind::kUniform: {
        const double x = f.lo + (f.hi - f.lo) * u(f);
        ep_.values[f.column] = fmt("%.5f", x);
        ep_.numeric[f.column] = x;
        return x;
      }
      case Factor::Kind::kIntUniform: {
        const auto n = static_cast<std::uint64_t>(f.hi - f.lo + 1.0);
        const long x =
            static_cast<long>(f.lo) + static_cast<long>(std::min<std::uint64_t>(
                                          n - 1, static_cast<std::uint64_t>(u(f) * static_cast<double>(n))));
        ep_.values[f.column] = std::to_string(x);
        ep_.numeric[f.column] = static_cast<double>(x);
        return x;
      }
      case Factor::Kind::kGaitCycle: {
        const double a = f.lo + (f.hi - f.lo) * u(f);
        ep_.values[f.column] = fmt("%.5f", a);
        ep_.numeric[f.column] = a;
        return a * period_s;
      }
      case Factor::Kind::kChoice: {
        std::size_t n = f.choices.size(), skip = n;
        if (f.distinct_from_previous && prev != nullptr)
          for (std::size_t k = 0; k < f.choices.size(); ++k)
            if (f.choices[k] == *prev) skip = k;
        if (skip < n) --n;
        std::size_t k =
            n == 0 ? 0
                   : std::min<std::size_t>(n - 1, static_cast<std::size_t>(u(f) * static_cast<double>(n)));
        if (skip < f.choices.size() && k >= skip) ++k;
        last_choice_ = static_cast<long>(k);
        ep_.values[f.column] = f.labels[k];
        if (f.choices[k].is_number()) ep_.numeric[f.column] = f.choices[k].get<double>();
        return instantiate(f.choices[k], ptr + "/choice/" + std::to_string(k), period_s);
      }
    }
    return nullptr;
  }

  /// A template with its distributions drawn ("label" keys dropped, null items removed).
  json instantiate(const json& t, const std::string& ptr, double period_s) {
    if (is_dist(t)) return draw(ptr, period_s);
    if (t.is_object()) {
      json o = json::object();
      for (auto it = t.begin(); it != t.end(); ++it) {
        if (it.key() == "label") continue;
        o[it.key()] = instantiate(it.value(), ptr + "/" + it.key(), period_s);
      }
      return o;
    }
    if (t.is_array()) {
      json a = json::array();
      for (std::size_t i = 0; i < t.size(); ++i) {
        last_choice_ = -1;
        const std::string src = ptr + "/" + std::to_string(i);
        json v = instantiate(t[i], src, period_s);
        if (v.is_null()) continue;
        ep_.origins.push_back(
            {ptr + "/" + std::to_string(a.size()),
             is_dist(t[i]) && last_choice_ >= 0 ? src + "/choice/" + std::to_string(last_choice_) : src});
        a.push_back(std::move(v));
      }
      return a;
    }
    return t;
  }

  void run() {
    const json& s = c_.spec;
    ep_.index = index_;
    ep_.scenario_seed =
        draw_bits(seed_, static_cast<std::uint64_t>(index_), factor_id("/seed")) & ((1ull << 52) - 1);
    json sc = c_.base;
    sc["name"] = c_.name + "#" + std::to_string(index_);
    sc["seed"] = ep_.scenario_seed;
    sc["comment"] = "episode " + std::to_string(index_) + " of campaign " + c_.name + " (" + c_.path +
                    "), seed " + std::to_string(seed_);
    if (s.contains("duration_s")) sc["duration_s"] = instantiate(s["duration_s"], "/duration_s", 0.0);
    if (s.contains("initial")) {
      const json init = instantiate(s["initial"], "/initial", 0.0);
      if (!sc.contains("initial")) sc["initial"] = json::object();
      for (auto it = init.begin(); it != init.end(); ++it) sc["initial"][it.key()] = it.value();
    }
    // Speed: the commands, replaced.
    if (s.contains("speed")) {
      const json& sp = s["speed"];
      const double t0 = sp.value("start_s", 0.5);
      json v = instantiate(sp["v_des_mps"], "/speed/v_des_mps", 0.0);
      json cmds = json::array();
      cmds.push_back(json{{"t_s", t0}, {"cmd", "v_des"}, {"v_mps", v}});
      cmds.push_back(json{{"t_s", t0}, {"cmd", "start"}});
      ep_.v_des_mps.push_back(v.get<double>());
      double t_prev = t0;
      if (sp.contains("changes")) {
        for (std::size_t i = 0; i < sp["changes"].size(); ++i) {
          const std::string p = "/speed/changes/" + std::to_string(i);
          const json& ch = sp["changes"][i];
          const json prev = v;
          const double period = gait_period_at(c_, prev.get<double>());
          double t = 0.0;
          if (ch.contains("at_s")) {
            t = instantiate(ch["at_s"], p + "/at_s", period).get<double>();
          } else {
            t = ch["cycle_after_s"].get<double>() + draw(p + "/cycle_after_s", period).get<double>();
          }
          if (is_dist(ch["v_des_mps"]))
            v = draw(p + "/v_des_mps", period, &prev);
          else
            v = ch["v_des_mps"];
          t = std::max(t, t_prev);
          cmds.push_back(json{{"t_s", t}, {"cmd", "v_des"}, {"v_mps", v}});
          ep_.v_des_mps.push_back(v.get<double>());
          ep_.switch_t_s.push_back(t);
          t_prev = t;
        }
      }
      sc["commands"] = cmds;
    }
    for (const json& c : sc.value("commands", json::array()))
      if (c.value("cmd", "") == "v_des") ep_.v_final_mps = c.value("v_mps", 0.0);
    if (ep_.v_des_mps.empty()) ep_.v_des_mps.push_back(ep_.v_final_mps);
    const double period0 = gait_period_at(c_, ep_.v_des_mps.front());
    if (s.contains("pushes")) sc["pushes"] = instantiate(s["pushes"], "/pushes", period0);
    if (s.contains("faults")) sc["faults"] = instantiate(s["faults"], "/faults", period0);
    // Plant: a "plant" key only for a non-ideal plant (ideal campaigns run on a simulator without one).
    std::string profile = "ideal";
    json fields = json::object();
    if (s.contains("plant")) {
      const json& pl = s["plant"];
      if (pl.contains("profile"))
        profile = instantiate(pl["profile"], "/plant/profile", 0.0).get<std::string>();
      if (pl.contains("fields"))
        for (auto it = pl["fields"].begin(); it != pl["fields"].end(); ++it) {
          fields[json::json_pointer(it.key())] = instantiate(
              it.value(), "/plant/fields/" + stride::json_position::escape_pointer_token(it.key()), 0.0);
        }
    }
    if (!c_.plant_override.empty()) profile = c_.plant_override;
    ep_.plant = profile;
    if (profile != "ideal" || !fields.empty()) {
      json pl = fields;
      pl["profile"] = profile;
      sc["plant"] = pl;
    }
    if (s.contains("speed_window_s")) sc["speed_window_s"] = s["speed_window_s"];
    if (s.contains("speed_window_after_last_change_s")) {
      double t_last = 0.0;
      for (const json& c : sc.value("commands", json::array()))
        t_last = std::max(t_last, c.value("t_s", 0.0));
      const double dur = sc.value("duration_s", 10.0);
      const double from = std::min(t_last + s["speed_window_after_last_change_s"].get<double>(), dur);
      sc["speed_window_s"] = json::array({from, dur});
    }
    ep_.scenario = std::move(sc);
  }

 private:
  const Campaign& c_;
  std::uint64_t seed_;
  long index_;
  Episode& ep_;
  long last_choice_ = -1;
};

}  // namespace

bool parse_campaign(const std::string& text, const std::string& origin, const std::string& dir,
                    const std::string& default_firmware, Campaign& out, std::string* error) {
  json root;
  if (!stride::jsonr::parse_text(text, origin, root, error)) return false;
  Campaign c;
  c.path = origin;
  c.dir = dir;
  try {
    parse_root(root, dir, default_firmware, c);
  } catch (const FieldError& fe) {
    *error = stride::jsonr::format(text, origin, fe);
    return false;
  }
  // Every episode's scenario must parse: try the first ones (every alternative of a
  // choice is met with near certainty) and name the campaign field on a refusal.
  const long probe = std::min<long>(c.episodes, 200);
  for (long k = 0; k < probe; ++k) {
    Episode ep;
    std::string err;
    if (!generate(c, c.tune_seed, k, ep, &err)) {
      *error = origin + ": " + err;
      return false;
    }
    sh::Scenario sc;
    if (!episode_scenario(c, ep, sc, &err)) {
      // "<episode>:<line>: /pushes/0/delay_s: what" -> the same pointer in the campaign file.
      const auto p = err.find(": /");
      std::string ptr = p == std::string::npos ? std::string() : err.substr(p + 2);
      ptr = ptr.substr(0, ptr.find(':'));
      std::size_t best = 0;
      std::string mapped = ptr;
      for (const auto& [gen, src] : ep.origins)
        if (gen.size() > best && ptr.compare(0, gen.size(), gen) == 0 &&
            (ptr.size() == gen.size() || ptr[gen.size()] == '/')) {
          best = gen.size();
          mapped = src + ptr.substr(gen.size());
        }
      ptr = mapped;
      *error = stride::jsonr::format(
          text, origin,
          FieldError{ptr, "the scenario of episode " + std::to_string(k) + " is refused: " + err});
      return false;
    }
  }
  out = std::move(c);
  return true;
}

bool load_campaign(const std::string& path, const std::string& default_firmware, Campaign& out,
                   std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  return parse_campaign(ss.str(), path, dir, default_firmware, out, error);
}

bool generate(const Campaign& c, std::uint64_t seed, long index, Episode& out, std::string* error) {
  out = Episode{};
  try {
    Gen g(c, seed, index, out);
    g.run();
  } catch (const std::exception& e) {
    *error = "episode " + std::to_string(index) + ": " + e.what();
    return false;
  }
  return true;
}

bool episode_scenario(const Campaign& c, const Episode& ep, sh::Scenario& out, std::string* error) {
  (void)c;
  return sh::parse_scenario(ep.scenario.dump(2), "episode " + std::to_string(ep.index) + " scenario", out,
                            error);
}

bool firmware_config_path(const Campaign& c, const std::string& scratch, std::string& path,
                          std::string* error) {
  if (c.firmware_patch.is_null()) {
    path = c.firmware_config;
    return true;
  }
  std::ifstream in(c.firmware_config);
  if (!in) {
    *error = c.firmware_config + ": cannot open";
    return false;
  }
  std::stringstream text;
  text << in.rdbuf();
  json doc;
  if (!stride::jsonr::parse_text(text.str(), c.firmware_config, doc, error)) return false;
  doc.merge_patch(c.firmware_patch);
  std::ofstream o(scratch);
  o << doc.dump(2) << "\n";
  if (!o) {
    *error = scratch + ": write failed";
    return false;
  }
  path = scratch;
  return true;
}

std::unique_ptr<firmware::CoreTables> campaign_tables(const std::string& path, std::string* error) {
  const firmware::ConfigResult fc = firmware::load_config(path);
  if (!fc.config) {
    *error = fc.error.message();
    return nullptr;
  }
  auto t = std::make_unique<firmware::CoreTables>();
  firmware::load_core_tables(*t, fc.config->coordinator, fc.config->standing);
  return t;
}

// ---- measuring ----

bool reached(const Outcome& o, double t_s) {
  return t_s <= o.t_end_s && (o.fall_time_s < 0.0 || t_s < o.fall_time_s);
}

Outcome measure(const Episode& ep, const ex::RunResult& r) {
  Outcome o;
  o.index = ep.index;
  o.fall_time_s = r.sim.fell ? r.sim.fall_time_s : -1.0;
  o.t_end_s = r.t_end_s;
  o.mean_speed_mps = r.sim.mean_speed_mps;
  o.steps = r.sim.step_count;
  o.trip_time_s = r.tripped ? r.trip_t_s : -1.0;
  const std::string after_stop =
      r.controlled_stop_t_s >= 0.0 ? " (after a controlled stop: " + r.controlled_stop_reason + ")" : "";
  if (r.tripped) {
    o.outcome = "tripped";
    o.cause = r.trip_reason;
  } else if (r.sim.fell) {
    o.outcome = "fell";
    o.cause = r.sim.fall_reason;
  } else if (r.final_mode != "walk") {
    o.outcome = "stopped";
    o.cause = r.controlled_stop_t_s >= 0.0 ? "controlled stop: " + r.controlled_stop_reason
                                           : "mode " + r.final_mode + " at the end";
  } else {
    o.outcome = "survived";
  }
  // The class: a trip that came while the robot was already falling is part of the fall.
  const bool trip_first = r.tripped && (!r.sim.fell || r.trip_t_s < 0.0 || r.trip_t_s <= r.sim.fall_time_s);
  if (trip_first) {
    o.cls = r.sim.fell                                                       ? "safe_stop_fell"
            : r.trip_t_s >= 0.0 && r.t_end_s - r.trip_t_s >= kSafeStopSeen_s ? "safe_stop_up"
                                                                             : "safe_stop";
    o.cause += after_stop;
  } else if (r.sim.fell) {
    o.cls = "fell";
    o.cause = r.sim.fall_reason + after_stop + (r.tripped ? "; then tripped: " + r.trip_reason : "");
  } else if (r.final_mode == "walk") {
    o.cls = "walking";
  } else {
    o.cls = r.final_mode == "stand" ? "standing" : "not_walking";
  }
  if (o.outcome != "survived") o.mean_speed_mps = NAN;  // the window was not walked through
  o.speed_error_mps = o.outcome == "survived" ? r.sim.mean_speed_mps - ep.v_final_mps : NAN;
  // The lateral excursion from the decimated trace (to the fall).
  bool have0 = false;
  double y0 = 0.0;
  for (const ex::TraceRow& row : r.trace) {
    if (r.sim.fell && row.t_s > r.sim.fall_time_s) break;
    if (!have0) {
      y0 = row.com_m[1];
      have0 = true;
    }
    o.max_com_dev_y_m = std::max(o.max_com_dev_y_m, std::fabs(row.com_m[1] - y0));
  }
  std::vector<double> lo;
  for (const ex::WalkEvent& e : r.walk_events)
    if (!e.touchdown && e.foot == 0) lo.push_back(e.t_s);
  o.push_t_s = r.first_push_s;
  if (r.first_push_s >= 0.0) {
    o.push_phase = gait_phase(lo, r.first_push_s);
    for (const ex::TraceRow& row : r.trace)
      if (row.t_s >= r.first_push_s - 1e-9) {
        o.push_support = row.walk_phase == 1   ? "ds"
                         : row.walk_phase == 0 ? (row.walk_stance == 0 ? "l" : "r")
                                               : "";
        break;
      }
  }
  // A change after the fall (or the end) never happened while walking: no phase.
  for (double t : ep.switch_t_s) o.switch_phase.push_back(reached(o, t) ? gait_phase(lo, t) : -1.0);
  return o;
}

const char* to_string(SuccessRule::Kind k) { return k == SuccessRule::Kind::kNoFall ? "no_fall" : "walking"; }

std::string describe(const SuccessRule& r) {
  if (r.kind == SuccessRule::Kind::kNoFall)
    return "no_fall: no fall and no supervisor trip (walking, or standing after a controlled stop, at the "
           "end)";
  std::string s = "walking: no fall, no supervisor trip, still in walk mode at the end";
  if (r.min_speed_mps > 0.0 || !r.min_speed_by_plant_mps.empty()) {
    s += ", mean CoM speed over the speed window >= ";
    std::string sep;
    if (r.min_speed_mps > 0.0) {
      s += fmt("%.3g", r.min_speed_mps) + " m/s";
      sep = r.min_speed_by_plant_mps.empty() ? "" : " (";
    }
    bool first = true;
    for (const auto& [plant, v] : r.min_speed_by_plant_mps) {
      s += (first ? sep : std::string(", ")) + fmt("%.3g", v) + " m/s on " + plant;
      first = false;
    }
    if (r.min_speed_mps > 0.0 && !r.min_speed_by_plant_mps.empty()) s += ", else)";
  }
  return s;
}

const std::vector<std::string>& outcome_classes() {
  static const std::vector<std::string> k = {"walking",      "standing",  "not_walking",
                                             "safe_stop_up", "safe_stop", "safe_stop_fell",
                                             "fell",         "crashed",   "error"};
  return k;
}

bool succeeded(const Campaign& c, const Episode& ep, const Outcome& o) {
  if (c.success.kind == SuccessRule::Kind::kNoFall) return o.cls == "walking" || o.cls == "standing";
  if (o.cls != "walking") return false;
  const double v_min = c.success.min_speed_on(ep.plant);
  return !(v_min > 0.0) || (std::isfinite(o.mean_speed_mps) && o.mean_speed_mps >= v_min);
}

std::string outcome_to_line(const Outcome& o) {
  auto d = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j = {{"i", o.index},
            {"o", o.outcome},
            {"k", o.cls},
            {"s", o.success},
            {"c", o.cause},
            {"tt", d(o.trip_time_s)},
            {"f", d(o.fall_time_s)},
            {"t", d(o.t_end_s)},
            {"v", d(o.mean_speed_mps)},
            {"e", d(o.speed_error_mps)},
            {"y", d(o.max_com_dev_y_m)},
            {"pt", d(o.push_t_s)},
            {"pp", d(o.push_phase)},
            {"ps", o.push_support},
            {"n", o.steps}};
  json sw = json::array();
  for (double v : o.switch_phase) sw.push_back(d(v));
  j["sw"] = sw;
  return j.dump();
}

bool outcome_from_line(const std::string& line, Outcome& o) {
  try {
    const json j = json::parse(line);
    auto d = [](const json& v) { return v.is_null() ? NAN : v.get<double>(); };
    o.index = j.at("i").get<long>();
    o.outcome = j.at("o").get<std::string>();
    o.cls = j.at("k").get<std::string>();
    o.success = j.at("s").get<bool>();
    o.cause = j.at("c").get<std::string>();
    o.trip_time_s = d(j.at("tt"));
    o.fall_time_s = d(j.at("f"));
    o.t_end_s = d(j.at("t"));
    o.mean_speed_mps = d(j.at("v"));
    o.speed_error_mps = d(j.at("e"));
    o.max_com_dev_y_m = d(j.at("y"));
    o.push_t_s = d(j.at("pt"));
    o.push_phase = d(j.at("pp"));
    o.push_support = j.at("ps").get<std::string>();
    o.steps = j.at("n").get<int>();
    o.switch_phase.clear();
    for (const json& v : j.at("sw")) o.switch_phase.push_back(d(v));
  } catch (const json::exception&) {
    return false;
  }
  return true;
}

// ---- outputs ----

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

int max_changes(const std::vector<Episode>& eps) {
  std::size_t n = 0;
  for (const Episode& e : eps) n = std::max(n, e.switch_t_s.size());
  return static_cast<int>(n);
}

bool has_pushes(const Campaign& c) { return c.spec.contains("pushes") && !c.spec["pushes"].empty(); }

/// The outcome as a failure-group key: its class and the reason without its numbers
/// ("value ..."), a walk that ended below the minimum speed named as such.
std::string cause_key(const Outcome& o) {
  std::string c = o.cause;
  for (auto v = c.find(", value"); v != std::string::npos; v = c.find(", value", v + 1)) {
    const auto close = c.find(')', v);
    c.erase(v, close == std::string::npos ? std::string::npos : close - v);
  }
  if (o.cls == "walking" && c.empty()) c = "below the minimum speed";
  return (o.cls.empty() ? o.outcome : o.cls) + (c.empty() ? "" : ": " + c);
}

}  // namespace

std::string episodes_csv(const Campaign& c, const std::vector<Episode>& eps,
                         const std::vector<Outcome>& outs) {
  std::ostringstream os;
  const int nch = max_changes(eps);
  const bool push = has_pushes(c);
  os << "episode,scenario_seed,plant,planner";
  for (const Factor& f : c.factors) os << "," << f.column;
  os << ",v_des_start_mps";
  for (int i = 0; i < nch; ++i)
    os << ",switch" << i << "_t_s,switch" << i << "_to_mps,switch" << i << "_phase";
  if (push) os << ",push_t_s,push_phase,push_support";
  os << ",outcome,class,success,cause,fall_time_s,trip_time_s,t_end_s,steps,mean_speed_mps,speed_error_mps,"
        "max_com_dev_y_m\n";
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const Episode& e = eps[k];
    const Outcome& o = outs[k];
    os << e.index << "," << e.scenario_seed << "," << csv_field(e.plant) << "," << csv_field(c.planner);
    for (const Factor& f : c.factors) {
      const auto it = e.values.find(f.column);
      os << "," << (it == e.values.end() ? std::string() : csv_field(it->second));
    }
    os << "," << fmt("%.4f", e.v_des_mps.front());
    for (int i = 0; i < nch; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (ii < e.switch_t_s.size()) {
        const double ph = ii < o.switch_phase.size() ? o.switch_phase[ii] : -1.0;
        os << "," << fmt("%.4f", e.switch_t_s[ii]) << "," << fmt("%.4f", e.v_des_mps[ii + 1]) << ","
           << (ph >= 0.0 ? fmt("%.4f", ph) : std::string());
      } else {
        os << ",,,";
      }
    }
    if (push)
      os << "," << (o.push_t_s >= 0.0 ? fmt("%.4f", o.push_t_s) : std::string()) << ","
         << (o.push_phase >= 0.0 ? fmt("%.4f", o.push_phase) : std::string()) << "," << o.push_support;
    os << "," << o.outcome << "," << o.cls << "," << (o.success ? 1 : 0) << "," << csv_field(o.cause) << ","
       << (o.fall_time_s >= 0.0 ? fmt("%.4f", o.fall_time_s) : std::string()) << ","
       << (o.trip_time_s >= 0.0 ? fmt("%.4f", o.trip_time_s) : std::string()) << "," << fmt("%.4f", o.t_end_s)
       << "," << o.steps << "," << fmt("%.4f", o.mean_speed_mps) << "," << fmt("%.4f", o.speed_error_mps)
       << "," << fmt("%.4f", o.max_com_dev_y_m) << "\n";
  }
  return os.str();
}

namespace {

struct Bin {
  std::string label;
  double lo = NAN, hi = NAN;
  long n = 0, ok = 0;
};

json bins_json(const std::vector<Bin>& bins) {
  json a = json::array();
  for (const Bin& b : bins) {
    if (b.n == 0) continue;
    const Interval w = wilson(b.ok, b.n);
    json j = {{"bin", b.label},
              {"episodes", b.n},
              {"survived", b.ok},
              {"rate", static_cast<double>(b.ok) / static_cast<double>(b.n)},
              {"wilson95", {w.lo, w.hi}}};
    if (std::isfinite(b.lo)) j["range"] = {b.lo, b.hi};
    a.push_back(j);
  }
  return a;
}

std::vector<Bin> equal_bins(double lo, double hi, int n, const char* f) {
  std::vector<Bin> b(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Bin& x = b[static_cast<std::size_t>(i)];
    x.lo = lo + (hi - lo) * i / n;
    x.hi = lo + (hi - lo) * (i + 1) / n;
    x.label = "[" + fmt(f, x.lo) + ", " + fmt(f, x.hi) + ")";
  }
  return b;
}

void add_to(std::vector<Bin>& b, double lo, double hi, double x, bool ok) {
  if (!std::isfinite(x) || b.empty()) return;
  auto i = static_cast<long>(std::floor((x - lo) / (hi - lo) * static_cast<double>(b.size())));
  i = std::clamp<long>(i, 0, static_cast<long>(b.size()) - 1);
  ++b[static_cast<std::size_t>(i)].n;
  if (ok) ++b[static_cast<std::size_t>(i)].ok;
}

void add_cat(std::vector<Bin>& b, const std::string& label, bool ok) {
  auto it = std::find_if(b.begin(), b.end(), [&](const Bin& x) { return x.label == label; });
  if (it == b.end()) {
    b.push_back(Bin{label});
    it = b.end() - 1;
  }
  ++it->n;
  if (ok) ++it->ok;
}

}  // namespace

json summary(const Campaign& c, const std::vector<Episode>& eps, const std::vector<Outcome>& outs,
             const RunInfo& info) {
  json j;
  j["campaign"] = c.name;
  j["file"] = c.path;
  j["chain"] =
      "stride-firmware cycle (CanRobotIo, FirmwareCycle, supervisor) <-> in-process CAN buses <-> simhost "
      "emulated nodes + Simbody, lockstep; one episode per forked worker run";
  j["seed"] = info.seed;
  j["seed_kind"] = info.seed_kind;
  j["tune_seed"] = c.tune_seed;
  j["report_seed"] = c.report_seed;
  j["firmware_config"] = c.firmware_config;
  j["firmware_patched"] = !c.firmware_patch.is_null();
  j["stand"] = c.stand;
  j["planner"] = c.planner;
  std::set<std::string> plants;
  for (const Episode& e : eps) plants.insert(e.plant);
  j["plant"] = plants.size() == 1 ? json(*plants.begin())
                                  : json(std::vector<std::string>(plants.begin(), plants.end()));
  const long n = static_cast<long>(outs.size());
  long ok = 0;
  std::map<std::string, long> by_outcome;
  json by_class = json::object();
  for (const std::string& k : outcome_classes()) by_class[k] = 0;
  for (const Outcome& o : outs) {
    ok += o.success ? 1 : 0;
    ++by_outcome[o.outcome];
    const std::string k = o.cls.empty() ? std::string("error") : o.cls;
    by_class[k] = by_class.value(k, 0) + 1;
  }
  const Interval w = wilson(ok, n);
  j["episodes"] = n;
  j["success_rule"] = {{"rule", to_string(c.success.kind)}, {"what", describe(c.success)}};
  if (c.success.min_speed_mps > 0.0) j["success_rule"]["min_speed_mps"] = c.success.min_speed_mps;
  if (!c.success.min_speed_by_plant_mps.empty())
    j["success_rule"]["min_speed_by_plant_mps"] = c.success.min_speed_by_plant_mps;
  j["successes"] = ok;
  j["survived"] = ok;  // the successes under the old name (readers of earlier summaries)
  j["success_rate"] = n > 0 ? static_cast<double>(ok) / static_cast<double>(n) : 0.0;
  j["wilson95"] = {w.lo, w.hi};
  j["survival"] = describe(c.success);
  j["fall"] =
      "torso CoM below 0.6 m or tilt over 45 deg; a safe stop is a supervisor trip (torque ramped to zero)";
  j["outcome_classes"] = by_class;
  j["outcomes"] = by_outcome;

  // Speed error and excursion over the survivors.
  {
    double se = 0.0, sa = 0.0, smax = 0.0, ymax = 0.0, ysum = 0.0;
    long m = 0;
    for (const Outcome& o : outs) {
      if (o.outcome != "survived") continue;
      se += o.speed_error_mps;
      sa += std::fabs(o.speed_error_mps);
      smax = std::max(smax, std::fabs(o.speed_error_mps));
      ymax = std::max(ymax, o.max_com_dev_y_m);
      ysum += o.max_com_dev_y_m;
      ++m;
    }
    if (m > 0) {
      j["speed_error_mps"] = {{"mean", se / m}, {"mean_abs", sa / m}, {"max_abs", smax}, {"episodes", m}};
      j["max_com_dev_y_m"] = {{"mean", ysum / m}, {"max", ymax}, {"episodes", m}};
    }
  }

  // Rates by factor bin.
  json byf = json::object();
  for (const Factor& f : c.factors) {
    std::vector<Bin> b;
    const bool numeric_bins = f.kind == Factor::Kind::kUniform || f.kind == Factor::Kind::kGaitCycle ||
                              (f.kind == Factor::Kind::kIntUniform && f.hi - f.lo + 1 > 12);
    if (numeric_bins) b = equal_bins(f.lo, f.hi, f.kind == Factor::Kind::kIntUniform ? 6 : f.bins, "%.3g");
    for (std::size_t k = 0; k < eps.size(); ++k) {
      const bool s = outs[k].success;
      const auto it = eps[k].values.find(f.column);
      if (it == eps[k].values.end()) continue;
      if (numeric_bins)
        add_to(b, f.lo, f.hi, eps[k].numeric.at(f.column), s);
      else
        add_cat(b, it->second, s);
    }
    if (!numeric_bins)
      std::sort(b.begin(), b.end(), [](const Bin& a, const Bin& b2) { return a.label < b2.label; });
    byf[f.column] = bins_json(b);
  }
  // Measured phases (the place in the gait cycle, from the walk controller's left lift-offs).
  const int nch = max_changes(eps);
  // Per change: only the episodes still up when it came (a failure before it says nothing of it).
  json before = json::array();
  for (int i = 0; i < nch; ++i) {
    std::vector<Bin> b = equal_bins(0.0, 1.0, 8, "%.3g");
    std::vector<Bin> pair;
    long fails_before = 0;
    for (std::size_t k = 0; k < eps.size(); ++k) {
      const bool s = outs[k].success;
      const auto ii = static_cast<std::size_t>(i);
      if (ii >= eps[k].switch_t_s.size()) continue;
      if (!reached(outs[k], eps[k].switch_t_s[ii])) {
        ++fails_before;
        continue;
      }
      if (ii < outs[k].switch_phase.size() && outs[k].switch_phase[ii] >= 0.0)
        add_to(b, 0.0, 1.0, outs[k].switch_phase[ii], s);
      add_cat(pair, fmt("%.2f", eps[k].v_des_mps[ii]) + "->" + fmt("%.2f", eps[k].v_des_mps[ii + 1]), s);
    }
    before.push_back(fails_before);
    std::sort(pair.begin(), pair.end(), [](const Bin& a, const Bin& b2) { return a.label < b2.label; });
    byf["switch" + std::to_string(i) + "_phase"] = bins_json(b);
    byf["switch" + std::to_string(i) + "_pair"] = bins_json(pair);
  }
  if (nch > 0) {
    j["failed_before_change"] = before;
    const long reached_last = n - before.back().get<long>();
    long ok_last = 0;
    for (std::size_t k = 0; k < eps.size(); ++k)
      if (outs[k].success) ++ok_last;
    const Interval wl = wilson(ok_last, reached_last);
    j["after_last_change"] = {
        {"episodes", reached_last},
        {"survived", ok_last},
        {"rate", reached_last > 0 ? static_cast<double>(ok_last) / static_cast<double>(reached_last) : 0.0},
        {"wilson95", {wl.lo, wl.hi}},
        {"what", "the episodes still walking at the last speed change, and how many of them succeeded"}};
  }
  if (has_pushes(c)) {
    std::vector<Bin> b = equal_bins(0.0, 1.0, 8, "%.3g"), sup;
    for (std::size_t k = 0; k < eps.size(); ++k) {
      const bool s = outs[k].success;
      if (outs[k].push_phase >= 0.0) add_to(b, 0.0, 1.0, outs[k].push_phase, s);
      if (!outs[k].push_support.empty()) add_cat(sup, outs[k].push_support, s);
    }
    byf["push_phase"] = bins_json(b);
    byf["push_support"] = bins_json(sup);
  }
  {
    std::vector<Bin> b;
    for (std::size_t k = 0; k < eps.size(); ++k) add_cat(b, fmt("%.2f", eps[k].v_final_mps), outs[k].success);
    std::sort(b.begin(), b.end(), [](const Bin& a, const Bin& b2) { return a.label < b2.label; });
    byf["v_des_final_mps"] = bins_json(b);
  }
  j["by_factor"] = byf;

  // Failures: grouped by cause, and each with the command that reproduces it alone.
  std::map<std::string, std::vector<long>> groups;
  json fails = json::array();
  for (std::size_t k = 0; k < outs.size(); ++k) {
    const Outcome& o = outs[k];
    if (o.success) continue;
    groups[cause_key(o)].push_back(o.index);
    const std::string dir = info.out_dir + "/episode_" + std::to_string(o.index);
    json fj = {{"episode", o.index},
               {"outcome", o.outcome},
               {"class", o.cls},
               {"cause", o.cause},
               {"reproduce", info.reproduce_prefix + " --seed " + std::to_string(info.seed) + " --episode " +
                                 std::to_string(o.index) + " -o " + dir}};
    if (o.fall_time_s >= 0.0) fj["fall_time_s"] = o.fall_time_s;
    if (o.trip_time_s >= 0.0) fj["trip_time_s"] = o.trip_time_s;
    if (o.cls == "walking" && std::isfinite(o.mean_speed_mps)) fj["mean_speed_mps"] = o.mean_speed_mps;
    fails.push_back(fj);
  }
  json gj = json::array();
  for (const auto& [key, idx] : groups)
    gj.push_back({{"cause", key}, {"count", idx.size()}, {"episodes", idx}});
  std::sort(gj.begin(), gj.end(), [](const json& a, const json& b) { return a["count"] > b["count"]; });
  j["failures_by_cause"] = gj;
  j["failures"] = fails;

  // What the plot script draws from episodes.csv.
  json plots = json::object();
  for (const Factor& f : c.factors) {
    const std::string& col = f.column;
    auto ends = [&](const char* s) {
      const std::string t = s;
      return col.size() >= t.size() && col.compare(col.size() - t.size(), t.size(), t) == 0;
    };
    if (col.rfind("pushes.", 0) == 0 && ends("impulse_Ns")) plots["impulse"] = col;
    if (col.rfind("pushes.", 0) == 0 && ends("direction_deg")) plots["direction"] = col;
    if (col.rfind("plant.fields.", 0) == 0) plots["plant"].push_back(col);
    if (col.rfind("faults.", 0) == 0 && f.kind == Factor::Kind::kChoice) plots["fault"] = col;
  }
  plots["speed"] = "v_des_final_mps";
  if (nch > 0) plots["switch_phase"] = "switch" + std::to_string(nch - 1) + "_phase";
  if (has_pushes(c)) plots["push_phase"] = "push_phase";
  j["plots"] = plots;
  j["run"] = {{"jobs", info.jobs},
              {"ranks", info.ranks},
              {"wall_s", info.wall_s},
              {"episodes_per_min", info.wall_s > 0 ? 60.0 * static_cast<double>(n) / info.wall_s : 0.0},
              {"mpi_built", info.mpi_built}};
  return j;
}

}  // namespace stride::campaign
