#pragma once
/// @file
/// The policy-table blob format (tables/README.md) and its validating loader.
///
/// A blob is one table: a fixed 288-byte little-endian header (BlobHeader) followed
/// by the payload, one array per field, each starting at a 16-byte aligned offset
/// from the payload start. The loader checks everything (magic, version, header
/// size and CRC, rank/fields/axes sanity, sizes, payload CRC-32, finiteness of
/// every float and of every quantisation scale, what the consumer expects) and
/// never reads outside [data, data + size). No heap, no exceptions; real-time
/// safe but O(size) (CRC): call it at start-up, not in the 400 Hz cycle.

#include <cstddef>
#include <cstdint>

#include "stride/core/status.h"
#include "stride/core/tables/table.h"

namespace stride::core::tables {

inline constexpr char kBlobMagic[8] = {'S', 'T', 'R', 'D', 'T', 'B', 'L', '\0'};
inline constexpr std::uint16_t kBlobVersion = 1;
inline constexpr std::size_t kBlobNameLen = 40;
inline constexpr std::size_t kBlobAlign = 16;  ///< blob start and field offsets

/// One axis in the header (little-endian).
struct BlobAxis {
  float min;
  float max;
  std::uint32_t n;
  std::uint32_t reserved;  ///< 0
};
static_assert(sizeof(BlobAxis) == 16);

/// One field in the header. value = offset + scale * raw (int16); float32: raw value.
struct BlobField {
  std::uint8_t quant;        ///< Quant
  std::uint8_t reserved[3];  ///< 0
  float scale;
  float offset;
  float value_min;            ///< smallest decoded value in the field (informative, checked)
  float value_max;            ///< largest decoded value
  std::uint32_t data_offset;  ///< bytes from the payload start, multiple of kBlobAlign
  std::uint32_t data_bytes;   ///< num_points * element size
  std::uint32_t reserved2;    ///< 0
};
static_assert(sizeof(BlobField) == 32);

/// The blob header, exactly as stored.
struct BlobHeader {
  char magic[8];                 ///< kBlobMagic
  std::uint16_t version;         ///< kBlobVersion
  std::uint16_t header_bytes;    ///< sizeof(BlobHeader)
  std::uint16_t subsystem;       ///< Subsystem
  std::uint8_t rank;             ///< 1..kMaxRank
  std::uint8_t num_fields;       ///< 1..kMaxFields
  float v_des_mps;               ///< sagittal tables: desired speed; else 0
  std::uint32_t flags;           ///< 0 (reserved)
  std::uint64_t spec_hash;       ///< FNV-1a 64 of the effective spec (tools/dp)
  std::uint64_t payload_bytes;   ///< bytes after the header
  char name[kBlobNameLen];       ///< NUL-terminated, e.g. "sagittal_single_v0.56"
  BlobAxis axes[kMaxRank];       ///< unused entries zero
  BlobField fields[kMaxFields];  ///< unused entries zero
  std::uint32_t payload_crc32;   ///< CRC-32 (IEEE 802.3) of the payload bytes
  std::uint32_t header_crc32;    ///< CRC-32 of header bytes [0, offsetof(header_crc32))
  std::uint8_t reserved[8];      ///< 0
};
static_assert(sizeof(BlobHeader) == 288, "blob header layout is part of the format");
static_assert(sizeof(BlobHeader) % kBlobAlign == 0);
static_assert(offsetof(BlobHeader, spec_hash) == 24);
static_assert(offsetof(BlobHeader, name) == 40);
static_assert(offsetof(BlobHeader, axes) == 80);
static_assert(offsetof(BlobHeader, fields) == 144);
static_assert(offsetof(BlobHeader, payload_crc32) == 272);
static_assert(offsetof(BlobHeader, header_crc32) == 276);

/// What the consumer (coordinator, tests) expects of a table. Zero / false entries
/// are not checked.
struct TableExpectation {
  Subsystem subsystem{};  ///< must match unless check_subsystem is false
  bool check_subsystem = true;
  std::uint8_t rank = 0;        ///< 0: any
  std::uint8_t min_fields = 1;  ///< at least this many fields
  bool check_axes = false;      ///< compare axes[0..rank) (min, max, n)
  Axis axes[kMaxRank]{};
  float axis_tol = 1e-4f;  ///< allowed |difference| of min/max, relative to the span
};

/// Extra facts about a loaded blob (for inspect and logs).
struct BlobInfo {
  const char* name = nullptr;  ///< points into the blob (NUL-terminated, validated)
  std::uint64_t spec_hash = 0;
  std::uint32_t payload_crc32 = 0;
  std::uint64_t payload_bytes = 0;
  float value_min[kMaxFields]{};
  float value_max[kMaxFields]{};
};

/// CRC-32 (IEEE 802.3, reflected, init and xorout 0xFFFFFFFF) of n bytes, continuing crc.
[[nodiscard]] std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0) noexcept;

/// Validate a blob and, on kOk, fill *out with a view into it (and *info if non-null).
/// On any error *out is left zero. Statuses: kInvalidArgument (null or misaligned data),
/// kBadSize, kBadMagic, kBadVersion, kBadChecksum, kNonFinite, kBadAxes.
/// data must be 4-byte aligned (embedded blobs are 16-byte aligned).
[[nodiscard]] Status load_table(const void* data, std::size_t size, const TableExpectation& expect,
                                TableView* out, BlobInfo* info = nullptr) noexcept;

/// Validate without consumer expectations (subsystem not checked): for tools.
[[nodiscard]] Status load_any_table(const void* data, std::size_t size, TableView* out,
                                    BlobInfo* info = nullptr) noexcept;

/// Decoded value of field f at flat index i (no bounds check: i < t.num_points()).
[[nodiscard]] inline float field_value(const TableView& t, int f, std::size_t i) noexcept {
  const FieldDesc& d = t.fields[f];
  if (d.quant == Quant::kInt16) {
    return d.offset + d.scale * static_cast<float>(static_cast<const std::int16_t*>(t.field_data[f])[i]);
  }
  return static_cast<const float*>(t.field_data[f])[i];
}

}  // namespace stride::core::tables
