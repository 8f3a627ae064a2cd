#pragma once
/// @file
/// Preflight's table check: validates the policy tables embedded in the binary
/// (checksum, version, axes) through the core's loader. Not RT-safe (runs once
/// at start-up; the result is a Status the cycle's preflight looks at).

#include <string>

#include "stride/core/status.h"

namespace stride::firmware {

struct TablesCheck {
  stride::core::Status status = stride::core::Status::kNotReady;
  bool real = false;   ///< false: the table blobs / loader are not linked yet (temporary adapter)
  std::string note;    ///< what was checked, or why not
};

/// Validates every embedded table. Not RT-safe.
TablesCheck check_tables();

}  // namespace stride::firmware
