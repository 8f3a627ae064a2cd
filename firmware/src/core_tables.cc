#include "stride/firmware/core_tables.h"

#include <string>

#include "stride/tables/blobs.h"

namespace stride::firmware {

using stride::core::Status;

void load_core_tables(CoreTables& out, const stride::core::policy::CoordinatorConfig& coordinator,
                      const stride::core::policy::StandingConfig& standing) {
  const auto blobs = stride::tables::embedded_blobs();
  const Status s =
      stride::core::policy::assemble_policy_tables(blobs, &out.walking, &out.standing, &out.report);
  const auto& r = out.report;
  std::string note = std::to_string(r.blobs_loaded) + " embedded tables validated (checksum, version, axes)";
  if (r.blobs_rejected > 0) {
    out.check.status = r.first_error;
    note = std::to_string(r.blobs_rejected) + " embedded table(s) REFUSED, first: blob " +
           std::to_string(r.first_error_index) + ": " + stride::core::to_string(r.first_error);
  } else if (!r.standing_complete) {
    out.check.status = Status::kNotReady;
    note += "; the two standing tables are MISSING";
  } else {
    out.check.status = Status::kOk;
    const Status b = stride::core::policy::StandingController::build(
        out.standing.stand_x, out.standing.stand_y, standing, &out.standing_ctrl);
    out.standing_ready = b == Status::kOk;
    if (!out.standing_ready) {
      out.check.status = b;
      note += std::string("; standing controller refused the tables: ") + stride::core::to_string(b);
    }
  }
  if (r.walking_complete) {
    const Status b = stride::core::policy::Coordinator::build(out.walking, coordinator, &out.coordinator);
    out.walking_ready = b == Status::kOk;
    note += out.walking_ready ? "; walking set complete, coordinator built"
                              : std::string("; walking set complete but the coordinator refused it: ") +
                                    stride::core::to_string(b);
  } else {
    note += "; walking set incomplete (walk mode refused)";
  }
  if (s != Status::kOk && r.blobs_rejected == 0 && r.walking_complete)
    note += std::string(" (") + stride::core::to_string(s) + ")";
  out.check.note = note;
}

}  // namespace stride::firmware
