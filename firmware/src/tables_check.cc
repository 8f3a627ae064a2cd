#include "stride/firmware/tables_check.h"

namespace stride::firmware {

// TEMPORARY ADAPTER: the embedded blobs (stride_tables_blobs) and the validating
// loader (core/tables, issue 3) are not linked yet. Until they are, preflight's
// table check reports kOk and says plainly that nothing was checked.
TablesCheck check_tables() {
  TablesCheck c;
  c.status = stride::core::Status::kOk;
  c.real = false;
  c.note = "policy tables NOT checked: stride_tables_blobs / core/tables loader not linked yet (adapter)";
  return c;
}

}  // namespace stride::firmware
