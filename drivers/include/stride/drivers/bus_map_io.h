#pragma once
/// @file
/// Loading and saving the node-to-bus map (JSON, drivers/config/bus_map.json
/// format: cycle_rate_Hz, buses[{name, bitrate_bps, fd, data_bitrate_bps, nodes[]}],
/// nodes by name (proto::node_name) or number). Not RT-safe (files, heap).

#include <string>

#include "stride/drivers/bus_map.h"

namespace stride::drivers {

/// Parses a bus map from JSON text. Every Stride node must appear exactly once.
/// Returns false and sets *error on any problem ("<origin>:<line>:<column>: <json pointer>: what",
/// the origin "bus map" here, the path for load_bus_map; unknown keys are refused).
bool parse_bus_map(const std::string& json_text, BusMap& out, std::string* error);
/// Reads and parses a file.
bool load_bus_map(const std::string& path, BusMap& out, std::string* error);
/// The map as JSON text (the file format).
std::string bus_map_to_json(const BusMap& m);

/// Path of the default map in the source tree (compiled in).
const char* default_bus_map_path() noexcept;

}  // namespace stride::drivers
