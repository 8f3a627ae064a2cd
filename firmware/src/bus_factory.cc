#include "stride/firmware/bus_factory.h"

#include "stride/drivers/socketcan_bus.h"
#include "stride/drivers/virtual_bus.h"

namespace stride::firmware {

std::unique_ptr<stride::drivers::CanBus> open_bus(const BusConfig& bus, std::string& err) {
  switch (bus.kind) {
    case BusKind::kSocketCan: {
      stride::drivers::SocketCanOptions opt;
      opt.fd = bus.fd;
      opt.restart.mode =
          stride::drivers::RestartPolicy::Mode::kAuto;  // see README: restart-ms on the interface too
      return stride::drivers::SocketCanBus::open(bus.name, opt, &err);
    }
    case BusKind::kVirtual:
      return stride::drivers::VirtualBus::attach(bus.name, "firmware", &err);
    case BusKind::kInProcess:
      err = "bus " + bus.name +
            ": an in-process bus exists only inside one process (tests, the in-process demo)";
      return nullptr;
  }
  err = "unknown bus kind";
  return nullptr;
}

}  // namespace stride::firmware
