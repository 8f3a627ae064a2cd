#include "stride/dp/blob_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "stride/core/tables/blob.h"

namespace stride::dp {

namespace ct = stride::core::tables;

namespace {
void minmax(const std::vector<float>& v, float* lo, float* hi) {
  *lo = std::numeric_limits<float>::infinity();
  *hi = -*lo;
  for (float x : v) {
    if (!std::isfinite(x)) throw std::runtime_error("encode_blob: non-finite value in a field");
    *lo = std::min(*lo, x);
    *hi = std::max(*hi, x);
  }
}
// int16 affine: raw in [-32767, 32767]; value = offset + scale * raw.
void affine(float lo, float hi, float* scale, float* offset) {
  *offset = 0.5f * (lo + hi);
  const float span = hi - lo;
  *scale = span > 0.0f ? span / 65534.0f : 1.0f;
  // Make sure the extremes map into range after float rounding.
  *scale = std::nextafter(*scale, std::numeric_limits<float>::infinity());
}
}  // namespace

double int16_error_bound(const OwnedTable& t, int field) {
  float lo, hi, scale, offset;
  minmax(t.fields.at(field), &lo, &hi);
  affine(lo, hi, &scale, &offset);
  // Half a step of rounding plus float evaluation of offset + scale * raw.
  const double mag = std::max(std::fabs(lo), std::fabs(hi));
  return 0.5 * scale + 4.0 * std::numeric_limits<float>::epsilon() * (mag + std::fabs(offset));
}

std::vector<std::uint8_t> encode_blob(const OwnedTable& t, const EncodeOptions& opt) {
  if (t.axes.empty() || t.axes.size() > static_cast<std::size_t>(ct::kMaxRank))
    throw std::runtime_error("encode_blob: rank");
  if (t.fields.empty() || t.fields.size() > static_cast<std::size_t>(ct::kMaxFields))
    throw std::runtime_error("encode_blob: fields");
  if (t.name.size() >= ct::kBlobNameLen) throw std::runtime_error("encode_blob: name too long");
  const std::size_t n = t.num_points();
  ct::BlobHeader h;
  std::memset(&h, 0, sizeof h);
  std::memcpy(h.magic, ct::kBlobMagic, sizeof h.magic);
  h.version = ct::kBlobVersion;
  h.header_bytes = sizeof(ct::BlobHeader);
  h.subsystem = static_cast<std::uint16_t>(t.subsystem);
  h.rank = static_cast<std::uint8_t>(t.axes.size());
  h.num_fields = static_cast<std::uint8_t>(t.fields.size());
  h.v_des_mps = t.v_des_mps;
  h.spec_hash = t.spec_hash;
  std::memcpy(h.name, t.name.data(), t.name.size());
  for (std::size_t k = 0; k < t.axes.size(); ++k) {
    h.axes[k].min = static_cast<float>(t.axes[k].min);
    h.axes[k].max = static_cast<float>(t.axes[k].max);
    h.axes[k].n = static_cast<std::uint32_t>(t.axes[k].n);
  }
  std::vector<std::uint8_t> payload;
  for (std::size_t f = 0; f < t.fields.size(); ++f) {
    if (t.fields[f].size() != n) throw std::runtime_error("encode_blob: field size");
    ct::BlobField& d = h.fields[f];
    payload.resize((payload.size() + ct::kBlobAlign - 1) / ct::kBlobAlign * ct::kBlobAlign, 0);
    d.data_offset = static_cast<std::uint32_t>(payload.size());
    float lo, hi;
    minmax(t.fields[f], &lo, &hi);
    const ct::Quant q = t.store_float32 ? ct::Quant::kFloat32 : opt.quant;
    d.quant = static_cast<std::uint8_t>(q);
    if (q == ct::Quant::kFloat32) {
      d.scale = 1.0f;
      d.offset = 0.0f;
      d.data_bytes = static_cast<std::uint32_t>(4 * n);
      const std::size_t at = payload.size();
      payload.resize(at + 4 * n);
      std::memcpy(payload.data() + at, t.fields[f].data(), 4 * n);
      d.value_min = lo;
      d.value_max = hi;
    } else {
      affine(lo, hi, &d.scale, &d.offset);
      d.data_bytes = static_cast<std::uint32_t>(2 * n);
      const std::size_t at = payload.size();
      payload.resize(at + 2 * n);
      float dlo = std::numeric_limits<float>::infinity(), dhi = -dlo;
      for (std::size_t i = 0; i < n; ++i) {
        const double r = std::nearbyint((static_cast<double>(t.fields[f][i]) - d.offset) / d.scale);
        const auto raw = static_cast<std::int16_t>(std::clamp(r, -32767.0, 32767.0));
        std::memcpy(payload.data() + at + 2 * i, &raw, 2);
        const float dec = d.offset + d.scale * static_cast<float>(raw);
        dlo = std::min(dlo, dec);
        dhi = std::max(dhi, dec);
      }
      d.value_min = dlo;
      d.value_max = dhi;
    }
  }
  payload.resize((payload.size() + ct::kBlobAlign - 1) / ct::kBlobAlign * ct::kBlobAlign, 0);
  h.payload_bytes = payload.size();
  h.payload_crc32 = ct::crc32(payload.data(), payload.size());
  h.header_crc32 = ct::crc32(&h, offsetof(ct::BlobHeader, header_crc32));
  std::vector<std::uint8_t> blob(sizeof h + payload.size());
  std::memcpy(blob.data(), &h, sizeof h);
  std::memcpy(blob.data() + sizeof h, payload.data(), payload.size());
  return blob;
}

}  // namespace stride::dp
