#pragma once
// The `plant` section of a scenario (a profile name or file, or an object naming a
// profile plus overrides), parsed with the scenario's own reader so that its errors
// name the scenario file, its line and /plant/... . Internal to simhost/src.

#include <string>

#include "stride/drivers/json_reader.h"
#include "stride/simhost/plant.h"

namespace stride::simhost {

/// Parses `v` (at pointer `ptr` of the text named `origin`) into `out`. Throws
/// jsonr::FieldError (a field of this text) or jsonr::FormattedError (an error in a
/// profile file it names).
void parse_plant_section(const jsonr::Reader& r, const nlohmann::json& v, const std::string& ptr,
                         const std::string& origin, Plant& out);

/// The plants directory: $STRIDE_PLANTS_DIR, else the source tree's simhost/plants.
std::string plants_dir();

}  // namespace stride::simhost
