#include "stride/simhost/scenario.h"

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "plant_json.h"
#include "stride/drivers/json_position.h"
#include "stride/drivers/json_reader.h"
#include "stride/drivers/protocol.h"
#include "stride/simhost/plant.h"

namespace stride::simhost {

using nlohmann::json;

const char* to_string(GaitEvent e) {
  switch (e) {
    case GaitEvent::kLeftLiftoff:
      return "left_liftoff";
    case GaitEvent::kRightLiftoff:
      return "right_liftoff";
    case GaitEvent::kLeftTouchdown:
      return "left_touchdown";
    case GaitEvent::kRightTouchdown:
      return "right_touchdown";
  }
  return "?";
}

int line_of_offset(const std::string& text, std::size_t offset) {
  return json_position::line_of(text, offset);
}

namespace {

using jsonr::FieldError;
using jsonr::Reader;

using jsonr::check_keys;

std::uint8_t parse_node(const Reader& r, const json& obj, const std::string& ptr) {
  const json* v = r.get(obj, ptr, "node", true);
  using namespace stride::drivers::proto;
  if (v->is_number_integer()) {
    const int n = v->get<int>();
    if (n < 0 || n > 127 || node_index(static_cast<std::uint8_t>(n)) < 0)
      r.fail(ptr + "/node", "not a Stride node id: " + std::to_string(n));
    return static_cast<std::uint8_t>(n);
  }
  if (v->is_string()) {
    const std::string name = v->get<std::string>();
    for (std::uint8_t n : kAllNodes)
      if (name == node_name(n)) return n;
    std::string list;
    for (std::uint8_t n : kAllNodes) list += std::string(list.empty() ? "" : ", ") + node_name(n);
    r.fail(ptr + "/node", "unknown node \"" + name + "\" (nodes: " + list + ")");
  }
  r.fail(ptr + "/node", "expected a node id or name");
}

GaitEvent parse_event(const Reader& r, const std::string& ptr, const std::string& s) {
  for (GaitEvent e : {GaitEvent::kLeftLiftoff, GaitEvent::kRightLiftoff, GaitEvent::kLeftTouchdown,
                      GaitEvent::kRightTouchdown})
    if (s == to_string(e)) return e;
  r.fail(ptr,
         "unknown gait event \"" + s + "\" (left_liftoff, right_liftoff, left_touchdown, right_touchdown)");
}

void parse(const Reader& r, const json& root, Scenario& sc, const std::string& origin) {
  check_keys(r, root, "",
             {"name", "duration_s", "step_s", "seed", "actuator_lag_s", "initial", "commands", "pushes",
              "faults", "speed_window_s", "stop_after_fall_s", "plant", "comment"});
  if (const json* pl = r.get(root, "", "plant", false))
    parse_plant_section(r, *pl, "/plant", origin, sc.plant);
  sc.name = r.text(root, "", "name", sc.name);
  sc.duration_s = r.number(root, "", "duration_s", sc.duration_s, true, 0.0, 1e6);
  sc.step_s = r.number(root, "", "step_s", sc.step_s, false, 1e-6, 2.5e-3);
  const double n = 2.5e-3 / sc.step_s;
  if (std::fabs(n - std::round(n)) > 1e-9) r.fail("/step_s", "must divide the 2.5 ms control period");
  sc.seed = static_cast<std::uint64_t>(r.number(root, "", "seed", double(sc.seed), false, 0, 9.0e15));
  sc.actuator_lag_s = r.number(root, "", "actuator_lag_s", sc.actuator_lag_s, false, 0.0, 1.0);
  sc.stop_after_fall_s = r.number(root, "", "stop_after_fall_s", sc.stop_after_fall_s, false, 0.0, 1e6);
  sc.speed_window_s = r.vec<2>(root, "", "speed_window_s", sc.speed_window_s);
  if (const json* init = r.get(root, "", "initial", false)) {
    const std::string p = "/initial";
    check_keys(r, *init, p, {"knee_rad", "p_xy_m", "v_W_mps", "hold_until_torque", "hold_max_s"});
    sc.initial.knee_rad = r.number(*init, p, "knee_rad", sc.initial.knee_rad, false, 0.0, 2.0);
    sc.initial.p_xy_m = r.vec<2>(*init, p, "p_xy_m", sc.initial.p_xy_m);
    sc.initial.v_W_mps = r.vec<3>(*init, p, "v_W_mps", sc.initial.v_W_mps);
    sc.initial.hold_until_torque = r.boolean(*init, p, "hold_until_torque", sc.initial.hold_until_torque);
    sc.initial.hold_max_s = r.number(*init, p, "hold_max_s", sc.initial.hold_max_s, false, 0.0, 1e6);
  }
  if (const json* cmds = r.get(root, "", "commands", false)) {
    if (!cmds->is_array()) r.fail("/commands", "expected an array");
    for (std::size_t i = 0; i < cmds->size(); ++i) {
      const std::string p = "/commands/" + std::to_string(i);
      const json& c = (*cmds)[i];
      check_keys(r, c, p, {"t_s", "cmd", "v_mps", "comment"});
      CommandSpec cs;
      cs.t_s = r.number(c, p, "t_s", 0.0, true, 0.0, 1e6);
      const std::string k = r.text(c, p, "cmd", "", true);
      if (k == "start")
        cs.kind = CommandSpec::Kind::kStart;
      else if (k == "stop")
        cs.kind = CommandSpec::Kind::kStop;
      else if (k == "v_des") {
        cs.kind = CommandSpec::Kind::kVdes;
        cs.v_des_mps = r.number(c, p, "v_mps", 0.0, true, -2.0, 3.0);
      } else
        r.fail(p + "/cmd", "unknown command \"" + k + "\" (start, stop, v_des)");
      sc.commands.push_back(cs);
    }
  }
  if (const json* pushes = r.get(root, "", "pushes", false)) {
    if (!pushes->is_array()) r.fail("/pushes", "expected an array");
    for (std::size_t i = 0; i < pushes->size(); ++i) {
      const std::string p = "/pushes/" + std::to_string(i);
      const json& j = (*pushes)[i];
      check_keys(r, j, p,
                 {"t_s", "after", "occurrence", "delay_s", "duration_s", "force_N", "impulse_Ns",
                  "magnitude_N", "direction_deg", "comment"});
      PushSpec ps;
      ps.duration_s = r.number(j, p, "duration_s", ps.duration_s, false, 1e-6, 1e6);
      const bool has_t = j.contains("t_s"), has_after = j.contains("after");
      if (has_t == has_after) r.fail(p, "give exactly one of \"t_s\" (a time) or \"after\" (a gait event)");
      if (has_t) ps.t_s = r.number(j, p, "t_s", 0.0, true, 0.0, 1e6);
      if (has_after) {
        ps.at_phase = true;
        ps.event = parse_event(r, p + "/after", r.text(j, p, "after", "", true));
        ps.occurrence = static_cast<int>(r.number(j, p, "occurrence", 1, false, 1, 1e6));
        ps.delay_s = r.number(j, p, "delay_s", 0.0, false, 0.0, 1e6);
      }
      // The force: a vector, or a horizontal direction with a magnitude or an impulse.
      const bool has_f = j.contains("force_N");
      const bool has_mag = j.contains("magnitude_N"), has_imp = j.contains("impulse_Ns");
      if (int(has_f) + int(has_mag) + int(has_imp) != 1)
        r.fail(p,
               "give exactly one of \"force_N\" [x,y,z], \"magnitude_N\" or \"impulse_Ns\" (with "
               "direction_deg)");
      if (has_f) {
        ps.force_W_N = r.vec<3>(j, p, "force_N", {});
      } else {
        const double dir = r.number(j, p, "direction_deg", 0.0, true) * M_PI / 180.0;
        const double mag = has_mag ? r.number(j, p, "magnitude_N", 0.0, true, 0.0, 1e6)
                                   : r.number(j, p, "impulse_Ns", 0.0, true, 0.0, 1e6) / ps.duration_s;
        ps.force_W_N = {mag * std::cos(dir), mag * std::sin(dir), 0.0};
      }
      sc.pushes.push_back(ps);
    }
  }
  if (const json* faults = r.get(root, "", "faults", false)) {
    if (!faults->is_array()) r.fail("/faults", "expected an array");
    for (std::size_t i = 0; i < faults->size(); ++i) {
      const std::string p = "/faults/" + std::to_string(i);
      const json& j = (*faults)[i];
      check_keys(r, j, p,
                 {"t_s", "duration_s", "type", "node", "bus", "loss_rate", "corrupt_rate", "undetected_rate",
                  "delay_s", "comment"});
      FaultSpec fs;
      fs.t_s = r.number(j, p, "t_s", 0.0, true, 0.0, 1e6);
      fs.duration_s = r.number(j, p, "duration_s", fs.duration_s, false, 0.0, 1e30);
      const std::string type = r.text(j, p, "type", "", true);
      if (type == "silent" || type == "drive_fault" || type == "sensor_fault") {
        fs.kind = FaultSpec::Kind::kNode;
        fs.node.kind = type == "silent"        ? NodeFault::Kind::kSilent
                       : type == "drive_fault" ? NodeFault::Kind::kDriveFault
                                               : NodeFault::Kind::kSensorFault;
        fs.node.node = parse_node(r, j, p);
        if (fs.node.kind == NodeFault::Kind::kDriveFault &&
            stride::drivers::proto::joint_of_node(fs.node.node) < 0)
          r.fail(p + "/node", "drive_fault needs a joint drive node (1..12)");
        fs.node.t_start_s = fs.t_s;
        fs.node.duration_s = fs.duration_s;
      } else if (type == "bus" || type == "bus_off") {
        fs.kind = FaultSpec::Kind::kBus;
        fs.bus = static_cast<int>(r.number(j, p, "bus", -1, false, -1, 7));
        if (type == "bus_off") {
          fs.bus_faults.bus_off = true;
          if (!j.contains("duration_s")) fs.duration_s = 0.05;
        } else {
          fs.bus_faults.loss_rate = r.number(j, p, "loss_rate", 0.0, false, 0.0, 1.0);
          fs.bus_faults.corrupt_rate = r.number(j, p, "corrupt_rate", 0.0, false, 0.0, 1.0);
          fs.bus_faults.undetected_rate = r.number(j, p, "undetected_rate", 0.0, false, 0.0, 1.0);
          fs.bus_faults.delay_s = r.number(j, p, "delay_s", 0.0, false, 0.0, 10.0);
        }
      } else {
        r.fail(p + "/type",
               "unknown fault type \"" + type + "\" (silent, drive_fault, sensor_fault, bus, bus_off)");
      }
      sc.faults.push_back(fs);
    }
  }
}

}  // namespace

bool parse_scenario(const std::string& text, const std::string& origin, Scenario& out, std::string* error) {
  json root;
  if (!jsonr::parse_text(text, origin, root, error)) return false;
  Scenario sc;
  try {
    Reader r;
    parse(r, root, sc, origin);
  } catch (const FieldError& fe) {
    if (error) *error = jsonr::format(text, origin, fe);
    return false;
  } catch (const jsonr::FormattedError& fe) {
    if (error) *error = fe.message;
    return false;
  }
  out = std::move(sc);
  return true;
}

bool load_scenario(const std::string& path, Scenario& out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = path + ": cannot open";
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path, out, error);
}

}  // namespace stride::simhost
