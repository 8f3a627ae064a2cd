#pragma once
/// @file
/// Opens the CanBus of each configured bus (SocketCAN or the user-space
/// virtual bus). Not RT-safe: called once before the RT thread starts.

#include <memory>
#include <string>

#include "stride/drivers/can_bus.h"
#include "stride/firmware/config.h"

namespace stride::firmware {

/// Opens one bus as the firmware's endpoint. nullptr and `err` on failure
/// (e.g. an in-process bus, which no other process can reach).
std::unique_ptr<stride::drivers::CanBus> open_bus(const BusConfig& bus, std::string& err);

}  // namespace stride::firmware
