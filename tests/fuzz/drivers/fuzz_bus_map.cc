// libFuzzer: the JSON bus-map parser and the fault-spec parser never crash; an
// accepted map is complete and survives a JSON round trip.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "stride/drivers/bus_map_io.h"
#include "stride/drivers/virtual_bus.h"

using namespace stride::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  BusMap m;
  std::string err;
  if (parse_bus_map(text, m, &err)) {
    for (std::uint8_t n : proto::kAllNodes)
      if (m.bus_of(n) < 0 || m.bus_of(n) >= m.num_buses) std::abort();
    BusMap back;
    if (!parse_bus_map(bus_map_to_json(m), back, &err) || back.bus_of_node != m.bus_of_node) std::abort();
  }
  FaultConfig fc;
  (void)parse_fault_spec(text, fc, &err);
  return 0;
}
