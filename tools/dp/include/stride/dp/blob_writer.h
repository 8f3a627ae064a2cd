#pragma once
/// @file
/// Encoding an OwnedTable as a blob (format: tables/README.md, header struct in
/// core/tables/include/stride/core/tables/blob.h). Host code.

#include <cstdint>
#include <vector>

#include "stride/core/tables/table.h"
#include "stride/dp/owned_table.h"

namespace stride::dp {

struct EncodeOptions {
  core::tables::Quant quant = core::tables::Quant::kInt16;  ///< for every field
};

/// Encode a table into a self-checking blob (CRC-32 over header and payload).
[[nodiscard]] std::vector<std::uint8_t> encode_blob(const OwnedTable& t, const EncodeOptions& opt = {});

/// Worst-case absolute quantisation error of field f when encoded int16: scale/2
/// plus float rounding (the bound the tests check).
[[nodiscard]] double int16_error_bound(const OwnedTable& t, int field);

}  // namespace stride::dp
