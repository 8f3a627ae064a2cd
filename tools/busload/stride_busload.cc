// stride-busload: worst-case load of every CAN bus from the node-to-bus map.
//   stride-busload [--map FILE] [--limit PERCENT] [--verbose] [--json]
// Prints one line per bus (and each frame with --verbose); exits 1 when a bus
// is above the limit (default 50 %), 2 on a bad map.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "stride/drivers/bus_map_io.h"
#include "stride/drivers/busload.h"

using namespace stride::drivers;

int main(int argc, char** argv) {
  CLI::App app{"stride-busload: worst-case CAN bus load of the node-to-bus map (bit stuffing included)"};
  std::string path = default_bus_map_path();
  double limit_pct = 50.0;
  bool verbose = false, json = false;
  app.add_option("--map", path, "bus map JSON")->capture_default_str();
  app.add_option("--limit", limit_pct, "maximum worst-case load per bus, percent")->capture_default_str();
  app.add_flag("--verbose,-v", verbose, "list every frame");
  app.add_flag("--json", json, "machine-readable output");
  CLI11_PARSE(app, argc, argv);
  BusMap map;
  std::string err;
  if (!load_bus_map(path, map, &err)) {
    std::fprintf(stderr, "stride-busload: %s\n", err.c_str());
    return 2;
  }
  const auto loads = compute_bus_load(map);
  bool over = false;
  nlohmann::json j = nlohmann::json::array();
  if (!json)
    std::printf("map %s, %.0f Hz cycle, worst case (stuffed) frame lengths, limit %.1f %%\n", path.c_str(),
                map.cycle_rate_Hz, limit_pct);
  for (const BusLoad& L : loads) {
    const bool bad = L.load * 100.0 > limit_pct;
    over = over || bad;
    if (json) {
      nlohmann::json jb{{"bus", L.name},
                        {"bitrate_bps", L.bitrate_bps},
                        {"nodes", L.nodes},
                        {"bits_per_s", L.bits_per_s},
                        {"load_percent", L.load * 100.0},
                        {"cyclic_bits_per_cycle", L.cyclic_bits_per_cycle},
                        {"over_limit", bad}};
      j.push_back(jb);
      continue;
    }
    std::printf("%-6s %7u bit/s  %2d nodes  %5.0f cyclic bits/cycle  %9.0f bit/s  load %5.1f %%%s\n",
                L.name.c_str(), L.bitrate_bps, L.nodes, L.cyclic_bits_per_cycle, L.bits_per_s, L.load * 100.0,
                bad ? "  OVER LIMIT" : "");
    if (verbose)
      for (const BusLoadItem& it : L.items)
        std::printf("         %-28s %7.1f Hz x %3u bit = %8.0f bit/s\n", it.what.c_str(), it.rate_Hz, it.bits,
                    it.bits_per_s);
  }
  if (json) std::printf("%s\n", j.dump(2).c_str());
  return over ? 1 : 0;
}
