#include "stride/simhost/plant.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "plant_json.h"
#include "stride/drivers/json_reader.h"

#ifndef STRIDE_PLANTS_DIR
#define STRIDE_PLANTS_DIR "simhost/plants"
#endif

namespace stride::simhost {

using jsonr::FieldError;
using jsonr::FormattedError;
using jsonr::Reader;
using nlohmann::json;

namespace {

// ---- the field table: every plant field once (path, member, range, unit) ----

enum class Kind : std::uint8_t { kDouble, kInt, kBool, kString, kVec3, kBoxes };

struct Field {
  const char* path;  // dotted member path = JSON path ("sensors.encoder.resolution_rad")
  Kind kind;
  void* (*member)(Plant&);
  double lo, hi;        // numbers: the accepted range (vec3: per element)
  const char* unit;     // for the documentation and error messages
  const char* choices;  // strings: "a|b"
};

#define STRIDE_PF(kind, path, lo, hi, unit)                                        \
  Field {                                                                          \
#path, kind, [](Plant & p) -> void* { return &p.path; }, lo, hi, unit, nullptr \
  }
#define STRIDE_PS(path, choices)                                                        \
  Field {                                                                               \
#path, Kind::kString, [](Plant & p) -> void* { return &p.path; }, 0, 0, "", choices \
  }

const Field kFields[] = {
    STRIDE_PF(Kind::kDouble, sensors.encoder.resolution_rad, 0.0, 0.1, "rad"),
    STRIDE_PF(Kind::kDouble, sensors.encoder.noise_rad, 0.0, 0.1, "rad"),
    STRIDE_PF(Kind::kBool, sensors.joint_velocity.differentiated, 0, 1, ""),
    STRIDE_PF(Kind::kDouble, sensors.joint_velocity.drive_rate_hz, 100.0, 1e5, "Hz"),
    STRIDE_PF(Kind::kDouble, sensors.joint_velocity.lowpass_hz, 0.0, 1e4, "Hz"),
    STRIDE_PF(Kind::kDouble, sensors.joint_velocity.noise_radps, 0.0, 10.0, "rad/s"),
    STRIDE_PF(Kind::kDouble, sensors.gyro.noise_density_dps_rthz, 0.0, 10.0, "deg/s/sqrt(Hz)"),
    STRIDE_PF(Kind::kDouble, sensors.gyro.bias_dps, 0.0, 100.0, "deg/s"),
    STRIDE_PF(Kind::kDouble, sensors.gyro.bias_instability_dph, 0.0, 1e8, "deg/h/sqrt(h)"),
    STRIDE_PF(Kind::kDouble, sensors.accel.noise_density_ug_rthz, 0.0, 1e6, "ug/sqrt(Hz)"),
    STRIDE_PF(Kind::kDouble, sensors.accel.bias_mg, 0.0, 1000.0, "mg"),
    STRIDE_PF(Kind::kDouble, sensors.ahrs.tilt_bias_deg, 0.0, 45.0, "deg"),
    STRIDE_PF(Kind::kDouble, sensors.ahrs.tilt_noise_deg, 0.0, 10.0, "deg"),
    STRIDE_PF(Kind::kDouble, sensors.ahrs.yaw_drift_deg_per_min, -600.0, 600.0, "deg/min"),
    STRIDE_PF(Kind::kDouble, sensors.foot_ft.force_noise_N, 0.0, 1000.0, "N"),
    STRIDE_PF(Kind::kDouble, sensors.foot_ft.force_offset_max_N, 0.0, 1000.0, "N"),
    STRIDE_PF(Kind::kDouble, sensors.foot_ft.moment_noise_Nm, 0.0, 100.0, "N m"),
    STRIDE_PF(Kind::kDouble, sensors.foot_ft.scale_error_max, 0.0, 0.5, ""),
    STRIDE_PF(Kind::kInt, sensors.latency_periods, 0, 40, "control periods"),
    STRIDE_PF(Kind::kInt, actuators.servo_order, 0, 2, ""),
    STRIDE_PF(Kind::kDouble, actuators.bandwidth_hz, 0.0, 1000.0, "Hz"),
    STRIDE_PF(Kind::kDouble, actuators.damping, 0.05, 10.0, ""),
    STRIDE_PF(Kind::kDouble, actuators.torque_noise_Nm, 0.0, 100.0, "N m"),
    STRIDE_PF(Kind::kInt, actuators.transport_delay_periods, 0, 40, "control periods"),
    STRIDE_PF(Kind::kDouble, actuators.coulomb_Nm, 0.0, 100.0, "N m"),
    STRIDE_PF(Kind::kDouble, actuators.viscous_Nms_per_rad, 0.0, 100.0, "N m s/rad"),
    STRIDE_PF(Kind::kBool, actuators.hard_stops, 0, 1, ""),
    STRIDE_PF(Kind::kDouble, actuators.hard_stop_stiffness_Nm_per_rad, 0.0, 1e7, "N m/rad"),
    STRIDE_PF(Kind::kDouble, actuators.hard_stop_damping_Nms_per_rad, 0.0, 1e5, "N m s/rad"),
    STRIDE_PF(Kind::kDouble, body.mass_error_max_frac, 0.0, 0.5, ""),
    STRIDE_PF(Kind::kDouble, body.com_error_max_m, 0.0, 0.2, "m"),
    STRIDE_PF(Kind::kDouble, body.inertia_error_max_frac, 0.0, 0.5, ""),
    STRIDE_PF(Kind::kDouble, body.payload_kg, 0.0, 100.0, "kg"),
    STRIDE_PF(Kind::kVec3, body.payload_p_T_m, -1.0, 1.0, "m"),
    STRIDE_PF(Kind::kDouble, body.leg_length_error_max_m, 0.0, 0.1, "m"),
    STRIDE_PS(feet.model, "point|rigid"),
    STRIDE_PF(Kind::kDouble, feet.sole_length_m, 0.05, 0.5, "m"),
    STRIDE_PF(Kind::kDouble, feet.sole_width_m, 0.03, 0.3, "m"),
    STRIDE_PF(Kind::kDouble, feet.foot_mass_kg, 0.1, 5.0, "kg"),
    STRIDE_PF(Kind::kDouble, ground.mu, 0.0, 2.0, ""),
    STRIDE_PS(ground.contact_law, "damped|bouncy"),
    STRIDE_PF(Kind::kDouble, ground.stiffness_Npm, 1e3, 1e8, "N/m"),
    STRIDE_PF(Kind::kDouble, ground.damping_Nspm, 0.0, 1e6, "N s/m"),
    STRIDE_PF(Kind::kDouble, ground.restitution, 0.0, 1.0, ""),
    STRIDE_PF(Kind::kDouble, ground.slope_pitch_deg, -30.0, 30.0, "deg"),
    STRIDE_PF(Kind::kDouble, ground.slope_roll_deg, -30.0, 30.0, "deg"),
    STRIDE_PF(Kind::kBoxes, ground.boxes, 0, 0, ""),
    STRIDE_PF(Kind::kDouble, ground.rough_amplitude_m, 0.0, 0.1, "m"),
    STRIDE_PF(Kind::kDouble, ground.rough_cell_m, 0.01, 10.0, "m"),
    STRIDE_PF(Kind::kDouble, ground.rough_x_min_m, -1e9, 1e9, "m"),
    STRIDE_PF(Kind::kDouble, ground.rough_x_max_m, -1e9, 1e9, "m"),
    STRIDE_PF(Kind::kInt, can.retry_limit, 0, 1000, "retransmissions"),
    STRIDE_PF(Kind::kDouble, can.retransmit_s, 0.0, 0.01, "s"),
    STRIDE_PF(Kind::kDouble, can.undetected_rate, 0.0, 1.0, "per frame"),
};

#undef STRIDE_PF
#undef STRIDE_PS

std::string slashes(std::string dotted) {
  for (char& c : dotted)
    if (c == '.') c = '/';
  return dotted;
}

const Field* find_field(const std::string& dotted) {
  for (const Field& f : kFields)
    if (dotted == f.path) return &f;
  return nullptr;
}

bool is_group(const std::string& dotted) {
  const std::string pre = dotted + ".";
  for (const Field& f : kFields)
    if (std::string(f.path).rfind(pre, 0) == 0) return true;
  return false;
}

// The keys known directly under the group `dotted` ("" = top level).
std::string known_keys(const std::string& dotted, bool top) {
  std::set<std::string> keys;
  const std::string pre = dotted.empty() ? "" : dotted + ".";
  for (const Field& f : kFields) {
    const std::string p = f.path;
    if (p.rfind(pre, 0) != 0) continue;
    const std::string rest = p.substr(pre.size());
    keys.insert(rest.substr(0, rest.find('.')));
  }
  std::string list = top ? "profile, name, " : "";
  for (const std::string& k : keys) list += k + ", ";
  return list + "why, _comment";
}

void read_field(const Reader& r, const Field& f, const json& v, const std::string& ptr, Plant& p) {
  void* m = f.member(p);
  switch (f.kind) {
    case Kind::kDouble:
      *static_cast<double*>(m) = r.number_at(v, ptr, f.lo, f.hi);
      break;
    case Kind::kInt:
      *static_cast<int*>(m) =
          static_cast<int>(r.integer_at(v, ptr, static_cast<long long>(f.lo), static_cast<long long>(f.hi)));
      break;
    case Kind::kBool:
      *static_cast<bool*>(m) = r.boolean_at(v, ptr);
      break;
    case Kind::kVec3:
      *static_cast<std::array<double, 3>*>(m) = r.vec_at<3>(v, ptr, f.lo, f.hi);
      break;
    case Kind::kString: {
      if (!v.is_string()) r.fail(ptr, "expected a string");
      const std::string s = v.get<std::string>();
      std::string c = f.choices;
      bool ok = false;
      for (std::size_t a = 0; a <= c.size();) {
        std::size_t b = c.find('|', a);
        if (b == std::string::npos) b = c.size();
        ok = ok || c.substr(a, b - a) == s;
        a = b + 1;
      }
      for (char& ch : c)
        if (ch == '|') ch = ',';
      if (!ok) r.fail(ptr, "unknown value \"" + s + "\" (one of: " + c + ")");
      *static_cast<std::string*>(m) = s;
      break;
    }
    case Kind::kBoxes: {
      if (!v.is_array()) r.fail(ptr, "expected an array of boxes");
      std::vector<GroundBox> boxes;
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string bp = ptr + "/" + std::to_string(i);
        const json& b = v[i];
        jsonr::check_keys(r, b, bp, {"center_xy_m", "size_xy_m", "height_m", "why", "_comment"});
        GroundBox g;
        g.center_xy_m = r.vec_at<2>(*r.get(b, bp, "center_xy_m", true), bp + "/center_xy_m", -1e4, 1e4);
        g.size_xy_m = r.vec_at<2>(*r.get(b, bp, "size_xy_m", true), bp + "/size_xy_m", 0.0, 1e4);
        g.height_m = r.number(b, bp, "height_m", 0.0, true, -1.0, 1.0);
        boxes.push_back(g);
      }
      *static_cast<std::vector<GroundBox>*>(m) = std::move(boxes);
      break;
    }
  }
}

// Applies the fields of object `obj` (group `dotted`, at pointer `ptr`) onto `p`.
void apply_object(const Reader& r, const json& obj, const std::string& dotted, const std::string& ptr,
                  Plant& p) {
  if (!obj.is_object()) r.fail(ptr.empty() ? "" : ptr, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string& k = it.key();
    const std::string kp = ptr + "/" + k;
    if (k == "why" || k == "_comment") {
      if (!it->is_string()) r.fail(kp, "expected a string");
      continue;
    }
    if (dotted.empty() && (k == "profile" || k == "name")) {
      if (!it->is_string()) r.fail(kp, "expected a string");
      continue;  // handled by the caller
    }
    const std::string full = dotted.empty() ? k : dotted + "." + k;
    if (const Field* f = find_field(full)) {
      read_field(r, *f, *it, kp, p);
    } else if (is_group(full)) {
      apply_object(r, *it, full, kp, p);
    } else {
      r.fail(kp, "unknown field \"" + k + "\" (known: " + known_keys(dotted, dotted.empty()) + ")");
    }
  }
}

// Checks between fields, after the whole profile (base + overrides) is known.
void check_consistency(const Reader& r, const Plant& p, const std::string& ptr) {
  if (p.actuators.servo_order > 0 && p.actuators.bandwidth_hz <= 0.0)
    r.fail(ptr + "/actuators/bandwidth_hz",
           "a servo of order " + std::to_string(p.actuators.servo_order) + " needs bandwidth_hz > 0");
}

std::string read_file(const std::string& path, bool* ok) {
  std::ifstream in(path);
  *ok = static_cast<bool>(in);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool looks_like_file(const std::string& s) {
  return s.find('/') != std::string::npos || (s.size() > 5 && s.compare(s.size() - 5, 5, ".json") == 0);
}

// The file a profile reference names: a path (relative: to `base_dir` when given and
// the file is there, else to the working directory) or a name in the plants directory.
std::string resolve(const std::string& name_or_file, const std::string& base_dir) {
  if (!looks_like_file(name_or_file)) return plants_dir() + "/" + name_or_file + ".json";
  namespace fs = std::filesystem;
  const fs::path p(name_or_file);
  if (p.is_relative() && !base_dir.empty() && fs::exists(fs::path(base_dir) / p))
    return (fs::path(base_dir) / p).string();
  return name_or_file;
}

std::string dir_of(const std::string& path) {
  const std::filesystem::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string();
}

std::string stem_of(const std::string& path) { return std::filesystem::path(path).stem().string(); }

void load_file(const std::string& path, Plant& out, int depth);

// Applies a profile object from `text` (`origin`) onto `out`: its base first, then its fields.
void apply_profile(const Reader& r, const json& obj, const std::string& ptr, const std::string& origin,
                   const std::string& default_name, Plant& out, int depth) {
  if (!obj.is_object()) r.fail(ptr, "expected a profile name, a file or an object");
  Plant p;  // ideal unless a base profile is named
  if (const json* base = r.get(obj, ptr, "profile", false)) {
    if (!base->is_string()) r.fail(ptr + "/profile", "expected a string");
    if (depth > 8) r.fail(ptr + "/profile", "profiles nest more than 8 deep (a cycle?)");
    const std::string file = resolve(base->get<std::string>(), dir_of(origin));
    if (!std::filesystem::exists(file)) r.fail(ptr + "/profile", "no plant profile " + file);
    load_file(file, p, depth + 1);
  }
  apply_object(r, obj, "", ptr, p);
  check_consistency(r, p, ptr);
  p.name = r.text(obj, ptr, "name", default_name);
  out = std::move(p);
}

void load_file(const std::string& path, Plant& out, int depth) {
  bool ok = false;
  const std::string text = read_file(path, &ok);
  if (!ok) throw FormattedError{path + ": cannot open"};
  json root;
  std::string err;
  if (!jsonr::parse_text(text, path, root, &err)) throw FormattedError{err};
  try {
    Reader r;
    apply_profile(r, root, "", path, stem_of(path), out, depth);
  } catch (const FieldError& fe) {
    throw FormattedError{jsonr::format(text, path, fe)};
  }
}

void put(json& j, const char* dotted, const json& v) { j[json::json_pointer("/" + slashes(dotted))] = v; }

}  // namespace

std::string plants_dir() {
  const char* env = std::getenv("STRIDE_PLANTS_DIR");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(STRIDE_PLANTS_DIR);
}

void parse_plant_section(const Reader& r, const json& v, const std::string& ptr, const std::string& origin,
                         Plant& out) {
  if (v.is_string()) {
    const std::string file = resolve(v.get<std::string>(), dir_of(origin));
    if (!std::filesystem::exists(file)) r.fail(ptr, "no plant profile " + file);
    Plant p;
    load_file(file, p, 1);
    out = std::move(p);
    return;
  }
  std::string base = "ideal";
  if (v.is_object() && v.contains("profile") && v["profile"].is_string())
    base = stem_of(v["profile"].get<std::string>());
  apply_profile(r, v, ptr, origin, base + "+overrides", out, 1);
}

bool load_plant(const std::string& name_or_file, Plant& out, std::string* error) {
  const std::string file = resolve(name_or_file, "");
  try {
    if (!std::filesystem::exists(file))
      throw FormattedError{file + ": no such plant profile (a name in " + plants_dir() + " or a file)"};
    Plant p;
    load_file(file, p, 0);
    out = std::move(p);
  } catch (const FormattedError& e) {
    if (error) *error = e.message;
    return false;
  }
  return true;
}

std::string plant_to_json(const Plant& plant) {
  Plant& p = const_cast<Plant&>(plant);  // the table's accessors are non-const; nothing is written
  json j;
  j["name"] = p.name;
  for (const Field& f : kFields) {
    void* m = f.member(p);
    switch (f.kind) {
      case Kind::kDouble:
        put(j, f.path, *static_cast<double*>(m));
        break;
      case Kind::kInt:
        put(j, f.path, *static_cast<int*>(m));
        break;
      case Kind::kBool:
        put(j, f.path, *static_cast<bool*>(m));
        break;
      case Kind::kString:
        put(j, f.path, *static_cast<std::string*>(m));
        break;
      case Kind::kVec3:
        put(j, f.path, *static_cast<std::array<double, 3>*>(m));
        break;
      case Kind::kBoxes: {
        json a = json::array();
        for (const GroundBox& b : *static_cast<std::vector<GroundBox>*>(m))
          a.push_back({{"center_xy_m", b.center_xy_m}, {"size_xy_m", b.size_xy_m}, {"height_m", b.height_m}});
        put(j, f.path, a);
        break;
      }
    }
  }
  return j.dump();
}

}  // namespace stride::simhost
