// The blob loader: validates everything before handing out a view, never reads
// outside [data, data + size). See blob.h and tables/README.md.
#include "stride/core/tables/blob.h"

#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace stride::core::tables {
namespace {

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    t[i] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

bool finite(float x) { return std::isfinite(x); }

std::size_t element_bytes(Quant q) { return q == Quant::kInt16 ? 2u : 4u; }

}  // namespace

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) noexcept {
  const auto* p = static_cast<const std::uint8_t*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = kCrcTable[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

Status load_any_table(const void* data, std::size_t size, TableView* out, BlobInfo* info) noexcept {
  TableExpectation e;
  e.check_subsystem = false;
  return load_table(data, size, e, out, info);
}

Status load_table(const void* data, std::size_t size, const TableExpectation& expect, TableView* out,
                  BlobInfo* info) noexcept {
  if (out == nullptr) return Status::kInvalidArgument;
  *out = TableView{};
  if (data == nullptr) return Status::kInvalidArgument;
  if (reinterpret_cast<std::uintptr_t>(data) % 4u != 0) return Status::kInvalidArgument;
  if (size < sizeof(BlobHeader)) return Status::kBadSize;

  BlobHeader h;  // copy: no aliasing or alignment assumptions on the header
  std::memcpy(&h, data, sizeof(h));
  if (std::memcmp(h.magic, kBlobMagic, sizeof(kBlobMagic)) != 0) return Status::kBadMagic;
  if (h.version != kBlobVersion) return Status::kBadVersion;
  if (h.header_bytes != sizeof(BlobHeader)) return Status::kBadSize;
  if (crc32(data, offsetof(BlobHeader, header_crc32)) != h.header_crc32) return Status::kBadChecksum;
  // Bytes after the header CRC and the flags are reserved for later versions: must be zero.
  for (std::uint8_t r : h.reserved) {
    if (r != 0) return Status::kBadVersion;
  }
  if (h.flags != 0) return Status::kBadVersion;
  if (h.payload_bytes != size - sizeof(BlobHeader)) return Status::kBadSize;
  if (h.rank < 1 || h.rank > kMaxRank || h.num_fields < 1 || h.num_fields > kMaxFields) {
    return Status::kBadAxes;
  }
  if (h.subsystem < 1 || h.subsystem > static_cast<std::uint16_t>(Subsystem::kFitSwingY)) {
    return Status::kBadAxes;
  }
  if (std::memchr(h.name, '\0', kBlobNameLen) == nullptr) return Status::kBadSize;
  if (!finite(h.v_des_mps)) return Status::kNonFinite;

  // Axes: finite, increasing, n >= 2, product bounded by the payload.
  std::uint64_t points = 1;
  for (int k = 0; k < h.rank; ++k) {
    const BlobAxis& a = h.axes[k];
    if (!finite(a.min) || !finite(a.max)) return Status::kNonFinite;
    if (!(a.max > a.min) || a.n < 2) return Status::kBadAxes;
    if (a.n > h.payload_bytes) return Status::kBadSize;  // each point needs >= 2 bytes
    points *= a.n;
    if (points > h.payload_bytes) return Status::kBadSize;
  }

  // Fields: layout inside the payload, quantisation finite and positive.
  const auto* payload = static_cast<const std::uint8_t*>(data) + sizeof(BlobHeader);
  for (int f = 0; f < h.num_fields; ++f) {
    const BlobField& d = h.fields[f];
    if (d.quant != static_cast<std::uint8_t>(Quant::kFloat32) &&
        d.quant != static_cast<std::uint8_t>(Quant::kInt16)) {
      return Status::kBadVersion;
    }
    const auto q = static_cast<Quant>(d.quant);
    if (!finite(d.scale) || !finite(d.offset) || !finite(d.value_min) || !finite(d.value_max)) {
      return Status::kNonFinite;
    }
    if (q == Quant::kInt16 && !(d.scale > 0.0f)) return Status::kBadSize;
    if (q == Quant::kFloat32 && (d.scale != 1.0f || d.offset != 0.0f)) return Status::kBadSize;
    if (d.data_offset % kBlobAlign != 0) return Status::kBadSize;
    if (d.data_bytes != points * element_bytes(q)) return Status::kBadSize;
    if (static_cast<std::uint64_t>(d.data_offset) + d.data_bytes > h.payload_bytes) return Status::kBadSize;
    for (int g = 0; g < f; ++g) {  // fields must not overlap
      const BlobField& o = h.fields[g];
      const bool disjoint = d.data_offset >= static_cast<std::uint64_t>(o.data_offset) + o.data_bytes ||
                            o.data_offset >= static_cast<std::uint64_t>(d.data_offset) + d.data_bytes;
      if (!disjoint) return Status::kBadSize;
    }
  }

  if (crc32(payload, h.payload_bytes) != h.payload_crc32) return Status::kBadChecksum;

  // Finiteness of every float32 value; every decoded value within [value_min, value_max].
  for (int f = 0; f < h.num_fields; ++f) {
    const BlobField& d = h.fields[f];
    const std::uint8_t* p = payload + d.data_offset;
    float lo = INFINITY, hi = -INFINITY;
    if (static_cast<Quant>(d.quant) == Quant::kFloat32) {
      for (std::uint64_t i = 0; i < points; ++i) {
        float v;
        std::memcpy(&v, p + 4 * i, 4);
        if (!finite(v)) return Status::kNonFinite;
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
      }
    } else {
      std::int16_t rlo = 32767, rhi = -32768;
      for (std::uint64_t i = 0; i < points; ++i) {
        std::int16_t r;
        std::memcpy(&r, p + 2 * i, 2);
        rlo = r < rlo ? r : rlo;
        rhi = r > rhi ? r : rhi;
      }
      lo = d.offset + d.scale * static_cast<float>(rlo);
      hi = d.offset + d.scale * static_cast<float>(rhi);
      if (!finite(lo) || !finite(hi)) return Status::kNonFinite;
    }
    // The header's range must cover the data (tolerance: half a quantisation step).
    const float slack = static_cast<Quant>(d.quant) == Quant::kInt16 ? d.scale : 0.0f;
    if (lo < d.value_min - slack || hi > d.value_max + slack) return Status::kBadSize;
    if (info != nullptr) {
      info->value_min[f] = lo;
      info->value_max[f] = hi;
    }
  }

  // What the consumer expects.
  if (expect.check_subsystem && h.subsystem != static_cast<std::uint16_t>(expect.subsystem)) {
    return Status::kBadAxes;
  }
  if (expect.rank != 0 && h.rank != expect.rank) return Status::kBadAxes;
  if (h.num_fields < expect.min_fields) return Status::kBadAxes;
  if (expect.check_axes) {
    const int r = expect.rank != 0 ? expect.rank : h.rank;
    for (int k = 0; k < r; ++k) {
      const Axis& want = expect.axes[k];
      const BlobAxis& got = h.axes[k];
      const float tol = expect.axis_tol * (want.max - want.min);
      if (got.n != want.n || std::fabs(got.min - want.min) > tol || std::fabs(got.max - want.max) > tol) {
        return Status::kBadAxes;
      }
    }
  }

  TableView v;
  v.subsystem = static_cast<Subsystem>(h.subsystem);
  v.v_des_mps = h.v_des_mps;
  v.rank = h.rank;
  v.num_fields = h.num_fields;
  for (int k = 0; k < h.rank; ++k) v.axes[k] = Axis{h.axes[k].min, h.axes[k].max, h.axes[k].n};
  for (int f = 0; f < h.num_fields; ++f) {
    v.fields[f] = FieldDesc{static_cast<Quant>(h.fields[f].quant), h.fields[f].scale, h.fields[f].offset};
    v.field_data[f] = payload + h.fields[f].data_offset;
  }
  *out = v;
  if (info != nullptr) {
    info->name = static_cast<const char*>(data) + offsetof(BlobHeader, name);
    info->spec_hash = h.spec_hash;
    info->payload_crc32 = h.payload_crc32;
    info->payload_bytes = h.payload_bytes;
  }
  return Status::kOk;
}

}  // namespace stride::core::tables
