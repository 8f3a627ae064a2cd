#include "stride/firmware/bus_factory.h"

#if defined(HAVE_STRIDE_DRIVERS) || defined(HAVE_STRIDE_DRIVERS_VBUS) || defined(HAVE_STRIDE_DRIVERS_VIRTUAL)
#define STRIDE_FW_HAVE_VBUS 1
#include "stride/drivers/virtual_bus.h"
#endif
#if (defined(HAVE_STRIDE_DRIVERS) || defined(HAVE_STRIDE_DRIVERS_SOCKETCAN)) && __has_include("stride/drivers/socketcan_bus.h")
#define STRIDE_FW_HAVE_SOCKETCAN 1
#include "stride/drivers/socketcan_bus.h"
#endif

namespace stride::firmware {

std::unique_ptr<stride::drivers::CanBus> open_bus(const BusConfig& bus, std::string& err) {
  switch (bus.kind) {
    case BusKind::kSocketCan:
#ifdef STRIDE_FW_HAVE_SOCKETCAN
    {
      stride::drivers::SocketCanOptions opt;
      opt.fd = bus.fd;
      opt.restart.mode = stride::drivers::RestartPolicy::Mode::kAuto;  // see README: restart-ms on the interface too
      return stride::drivers::SocketCanBus::open(bus.name, opt, &err);
    }
#else
      err = "bus " + bus.name + ": SocketCAN support is not built into this binary (drivers issue 7 pending)";
      return nullptr;
#endif
    case BusKind::kVirtual:
#ifdef STRIDE_FW_HAVE_VBUS
      return stride::drivers::VirtualBus::attach(bus.name, "firmware", &err);
#else
      err = "bus " + bus.name + ": the user-space virtual bus is not built into this binary (drivers issue 7 pending)";
      return nullptr;
#endif
    case BusKind::kInProcess:
      err = "bus " + bus.name + ": an in-process bus exists only inside one process (tests, the in-process demo)";
      return nullptr;
  }
  err = "unknown bus kind";
  return nullptr;
}

}  // namespace stride::firmware
