#pragma once
/// @file
/// Assembling the coordinator's and the standing controller's tables from a set
/// of blobs (e.g. the embedded default set, stride::tables::embedded_blobs()).
///
/// Every blob is validated with the core loader (core/tables/blob.h) and sorted
/// by the Subsystem in its header; sagittal tables are grouped by their v_des
/// into SagittalSets (ascending v_des). The views point into the blobs, which
/// must outlive the result. No heap; O(total size) for the CRCs: call at start-up.

#include <cstddef>
#include <span>

#include "stride/core/policy/coordinator.h"
#include "stride/core/status.h"
#include "stride/tables/blobs.h"

namespace stride::core::policy {

/// The standing controller's two tables.
struct StandingTables {
  tables::TableView stand_x;  ///< kStandX {c_x, cdot_x}
  tables::TableView stand_y;  ///< kStandY {c_y, cdot_y}
};

/// What assemble_policy_tables found (for start-up logs).
struct AssemblyReport {
  int blobs_loaded = 0;
  int blobs_rejected = 0;  ///< failed validation (first failure in first_error)
  Status first_error = Status::kOk;
  int first_error_index = -1;     ///< index into the blob list
  bool walking_complete = false;  ///< every walking table present (and a fit for each)
  bool standing_complete = false;
};

/// Load and classify `blobs`. Returns kOk when the walking set is complete (at
/// least one sagittal set with single, double and fit tables, coronal single,
/// double, fit, swing x/y/z and the swing x/y fits) and every blob validated;
/// kBadSize/kBadChecksum/... for the first blob that failed validation;
/// kNotReady if a walking table is missing. *standing gets stand_x/stand_y
/// when present (report->standing_complete).
[[nodiscard]] Status assemble_policy_tables(std::span<const stride::tables::EmbeddedBlob> blobs,
                                            PolicyTables* walking, StandingTables* standing,
                                            AssemblyReport* report = nullptr) noexcept;

}  // namespace stride::core::policy
