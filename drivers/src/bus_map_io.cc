// JSON bus map (see bus_map_io.h).
#include "stride/drivers/bus_map_io.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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
template <typename U>
bool read_u32(const nlohmann::json& j, const char* key, std::uint32_t def, U& out) {
  if (!j.contains(key)) {
    out = static_cast<U>(def);
    return true;
  }
  const auto& v = j[key];
  if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xFFFFFFFFull) return false;
  out = static_cast<U>(v.get<std::uint64_t>());
  return true;
}

bool parse_bus_map_checked(const std::string& text, BusMap& out, std::string* error) {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("bus map: not a JSON object");
  BusMap m{};
  m.cycle_rate_Hz = j.value("cycle_rate_Hz", 400.0);
  if (!(m.cycle_rate_Hz > 0.0)) return fail("bus map: cycle_rate_Hz must be > 0");
  if (!j.contains("buses") || !j["buses"].is_array()) return fail("bus map: 'buses' array missing");
  const auto& buses = j["buses"];
  if (buses.empty() || buses.size() > static_cast<std::size_t>(kMaxBuses))
    return fail("bus map: 1.." + std::to_string(kMaxBuses) + " buses");
  m.bus_of_node.fill(-1);
  m.num_buses = static_cast<int>(buses.size());
  for (std::size_t b = 0; b < buses.size(); ++b) {
    const auto& jb = buses[b];
    if (!jb.is_object()) return fail("bus map: bus " + std::to_string(b) + " is not an object");
    BusSpec& s = m.buses[b];
    const std::string name = jb.value("name", "can" + std::to_string(b));
    if (name.empty() || name.size() >= s.name.size()) return fail("bus map: bad bus name '" + name + "'");
    std::copy(name.begin(), name.end(), s.name.begin());
    // Integers are read through read_u32: json::get<unsigned>() of a large float is UB
    // (found by fuzz_drivers_bus_map).
    if (!read_u32(jb, "bitrate_bps", 1000000u, s.bitrate_bps) ||
        !read_u32(jb, "data_bitrate_bps", 0u, s.data_bitrate_bps))
      return fail("bus map: " + name + ": bitrate_bps / data_bitrate_bps must be non-negative integers");
    s.fd = jb.value("fd", false);
    if (s.bitrate_bps == 0 || s.bitrate_bps > 1000000) return fail("bus map: " + name + ": bitrate_bps in 1..1000000");
    if (!jb.contains("nodes") || !jb["nodes"].is_array()) return fail("bus map: " + name + ": 'nodes' array missing");
    for (const auto& jn : jb["nodes"]) {
      const int n = node_from(jn);
      if (n < 0) return fail("bus map: " + name + ": unknown node " + jn.dump());
      auto& slot = m.bus_of_node[static_cast<std::size_t>(proto::node_index(static_cast<std::uint8_t>(n)))];
      if (slot >= 0) return fail(std::string("bus map: node ") + proto::node_name(static_cast<std::uint8_t>(n)) +
                                 " is on two buses");
      slot = static_cast<std::int8_t>(b);
    }
  }
  for (std::size_t i = 0; i < m.bus_of_node.size(); ++i)
    if (m.bus_of_node[i] < 0)
      return fail(std::string("bus map: node ") + proto::node_name(proto::kAllNodes[i]) + " is on no bus");
  out = m;
  return true;
}
}  // namespace

bool parse_bus_map(const std::string& text, BusMap& out, std::string* error) {
  // json::value() throws type_error when a field has the wrong type (e.g. "name": 5);
  // report it as a bad file instead (found by fuzz_drivers_bus_map).
  try {
    return parse_bus_map_checked(text, out, error);
  } catch (const nlohmann::json::exception& e) {
    if (error) *error = std::string("bus map: wrong type of a field: ") + e.what();
    return false;
  }
}

bool load_bus_map(const std::string& path, BusMap& out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = "cannot read " + path;
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_bus_map(ss.str(), out, error);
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
