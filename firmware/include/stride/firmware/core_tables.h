#pragma once
/// @file
/// The embedded policy tables (stride_tables_blobs), validated by the core's
/// loader and assembled for the coordinator and the standing controller
/// (core/policy's assemble_policy_tables). The result's TablesCheck is what
/// preflight looks at: a blob that fails validation (magic, version, size,
/// CRC, non-finite, axes) or missing standing tables refuse torque enable.
/// Not RT-safe: runs once at start-up; the views point into the binary's data.

#include <string>
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/core/policy/standing.h"

#include "stride/core/status.h"

namespace stride::firmware {

/// Preflight's view of the tables: kOk, or why torque enable is refused.
struct TablesCheck {
  stride::core::Status status = stride::core::Status::kNotReady;
  std::string note;  ///< what was checked, and what was refused
};

struct CoreTables {
  TablesCheck check;
  stride::core::policy::PolicyTables walking{};
  stride::core::policy::StandingTables standing{};
  stride::core::policy::AssemblyReport report{};
  stride::core::policy::StandingController standing_ctrl{};
  bool standing_ready = false;                      ///< standing_ctrl built from the embedded stand tables
  stride::core::policy::Coordinator coordinator{};  ///< the ICS coordinator over `walking`
  bool walking_ready = false;                       ///< coordinator built from the embedded walking set
};

/// Validates and assembles every embedded blob into `out` and builds the
/// standing controller (with `standing`) and the coordinator (with `coordinator`). Not RT-safe.
void load_core_tables(CoreTables& out, const stride::core::policy::CoordinatorConfig& coordinator = {},
                      const stride::core::policy::StandingConfig& standing = {});

}  // namespace stride::firmware
