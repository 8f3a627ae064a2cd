// JSON bus map (see bus_map_io.h).
#include "stride/drivers/bus_map_io.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "stride/drivers/json_reader.h"

namespace stride::drivers {

#ifndef STRIDE_DRIVERS_CONFIG_DIR
#define STRIDE_DRIVERS_CONFIG_DIR "drivers/config"
#endif

const char* default_bus_map_path() noexcept { return STRIDE_DRIVERS_CONFIG_DIR "/bus_map.json"; }

namespace {
int node_from(const nlohmann::json& v) {
  if (v.is_number_integer()) {
    const int n = v.get<int>();
    return (n > 0 && n < 128 && proto::node_index(static_cast<std::uint8_t>(n)) >= 0) ? n : -1;
  }
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    for (std::uint8_t n : proto::kAllNodes)
      if (s == proto::node_name(n)) return n;
  }
  return -1;
}
}  // namespace

namespace {

namespace jr = stride::jsonr;

void read_bus_map(const jr::json& root, BusMap& out) {
  jr::Object o(root, "", {"comment", "_comment*"});
  BusMap m{};
  m.cycle_rate_Hz = o.number("cycle_rate_Hz", 1e-3, 1e6, 400.0);
  const jr::json& buses = o.at("buses");
  if (!buses.is_array() || buses.empty() || buses.size() > static_cast<std::size_t>(kMaxBuses))
    jr::fail("/buses", "expected an array of 1.." + std::to_string(kMaxBuses) + " buses");
  m.bus_of_node.fill(-1);
  m.num_buses = static_cast<int>(buses.size());
  for (std::size_t b = 0; b < buses.size(); ++b) {
    const std::string p = "/buses/" + std::to_string(b);
    jr::Object jb(buses[b], p, o.comments());
    BusSpec& s = m.buses[b];
    const std::string name = jb.text("name", "can" + std::to_string(b));
    if (name.empty() || name.size() >= s.name.size())
      jr::fail(p + "/name",
               "bad bus name \"" + name + "\" (1.." + std::to_string(s.name.size() - 1) + " characters)");
    std::copy(name.begin(), name.end(), s.name.begin());
    s.bitrate_bps = static_cast<std::uint32_t>(jb.integer("bitrate_bps", 1, 1000000, 1000000));
    s.data_bitrate_bps = static_cast<std::uint32_t>(jb.integer("data_bitrate_bps", 0, 0xFFFFFFFFll, 0));
    s.fd = jb.boolean("fd", false);
    const jr::json& nodes = jb.at("nodes");
    if (!nodes.is_array()) jr::fail(p + "/nodes", "expected an array of node names or ids");
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      const int n = node_from(nodes[k]);
      if (n < 0) jr::fail(p + "/nodes/" + std::to_string(k), "unknown node " + nodes[k].dump());
      auto& slot = m.bus_of_node[static_cast<std::size_t>(proto::node_index(static_cast<std::uint8_t>(n)))];
      if (slot >= 0)
        jr::fail(p + "/nodes/" + std::to_string(k),
                 std::string("node ") + proto::node_name(static_cast<std::uint8_t>(n)) + " is on two buses");
      slot = static_cast<std::int8_t>(b);
    }
    jb.done();
  }
  o.done();
  for (std::size_t i = 0; i < m.bus_of_node.size(); ++i)
    if (m.bus_of_node[i] < 0)
      jr::fail("/buses", std::string("node ") + proto::node_name(proto::kAllNodes[i]) + " is on no bus");
  out = m;
}

bool parse_bus_map_from(const std::string& text, const std::string& origin, BusMap& out, std::string* error) {
  jr::json root;
  if (!jr::parse_text(text, origin, root, error)) return false;
  try {
    read_bus_map(root, out);
  } catch (const jr::FieldError& fe) {
    if (error) *error = jr::format(text, origin, fe);
    return false;
  } catch (const jr::json::exception& e) {
    if (error) *error = origin + ": " + e.what();
    return false;
  }
  return true;
}
}  // namespace

bool parse_bus_map(const std::string& text, BusMap& out, std::string* error) {
  return parse_bus_map_from(text, "bus map", out, error);
}

bool load_bus_map(const std::string& path, BusMap& out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = "cannot read " + path;
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_bus_map_from(ss.str(), path, out, error);
}

std::string bus_map_to_json(const BusMap& m) {
  nlohmann::json j;
  j["cycle_rate_Hz"] = m.cycle_rate_Hz;
  j["buses"] = nlohmann::json::array();
  for (int b = 0; b < m.num_buses; ++b) {
    const BusSpec& s = m.buses[static_cast<std::size_t>(b)];
    nlohmann::json jb;
    jb["name"] = std::string(s.name.data());
    jb["bitrate_bps"] = s.bitrate_bps;
    jb["fd"] = s.fd;
    if (s.data_bitrate_bps != 0) jb["data_bitrate_bps"] = s.data_bitrate_bps;
    jb["nodes"] = nlohmann::json::array();
    for (std::uint8_t n : proto::kAllNodes)
      if (m.bus_of(n) == b) jb["nodes"].push_back(proto::node_name(n));
    j["buses"].push_back(jb);
  }
  return j.dump(2);
}

}  // namespace stride::drivers
