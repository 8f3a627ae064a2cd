#include "stride/core/policy/fit.h"

#include <cmath>

#include "stride/core/policy/grid.h"

namespace stride::core::policy {

Parabola fit_samples(const float* f, std::size_t stride, std::uint32_t n, float u_min, float h) noexcept {
  std::uint32_t imin = 0;
  float fmin = f[0];
  for (std::uint32_t i = 1; i < n; ++i) {
    const float v = f[i * stride];
    if (v < fmin) {
      fmin = v;
      imin = i;
    }
  }
  const float u_i = u_min + static_cast<float>(imin) * h;
  if (n < 3) return Parabola{fmin, u_i, kMinCurvature};
  std::uint32_t c = imin;
  if (c < 1) c = 1;
  if (c > n - 2) c = n - 2;
  const float fm = f[(c - 1) * stride];
  const float f0 = f[c * stride];
  const float fp = f[(c + 1) * stride];
  const float d2 = fm - 2.0f * f0 + fp;
  if (!(d2 > 1e-9f * (std::fabs(f0) + 1.0f))) return Parabola{fmin, u_i, kMinCurvature};
  const float a = d2 / (2.0f * h * h);
  const float delta = h * (fm - fp) / (2.0f * d2);
  const float u_c = u_min + static_cast<float>(c) * h;
  float u0 = u_c + delta;
  const float u_lo = u_min - h;
  const float u_hi = u_min + static_cast<float>(n - 1) * h + h;
  if (u0 < u_lo || u0 > u_hi) {
    // Vertex far outside the grid (monotone edge): pin it one step out and make
    // the parabola pass through the grid minimum.
    u0 = u0 < u_lo ? u_lo : u_hi;
    const float d = u_i - u0;
    return Parabola{fmin - a * d * d, u0, a};
  }
  return Parabola{f0 - a * delta * delta, u0, a};
}

std::size_t fit_num_points(const tables::TableView& src, int fit_axis) noexcept {
  if (fit_axis < 0 || fit_axis >= src.rank || src.axes[fit_axis].n == 0) return 0;
  return src.num_points() / src.axes[fit_axis].n;
}

namespace {
float raw_at(const tables::TableView& v, std::size_t idx) noexcept {
  const tables::FieldDesc& d = v.fields[0];
  if (d.quant == tables::Quant::kFloat32) return static_cast<const float*>(v.field_data[0])[idx];
  return d.offset + d.scale * static_cast<float>(static_cast<const std::int16_t*>(v.field_data[0])[idx]);
}
}  // namespace

Status build_parabolic_fit(const tables::TableView& src, int fit_axis, tables::Subsystem id, float* buf,
                           std::size_t buf_len, tables::TableView* out) noexcept {
  if (out == nullptr || buf == nullptr) return Status::kInvalidArgument;
  if (src.rank < 2 || src.rank > tables::kMaxRank || fit_axis < 0 || fit_axis >= src.rank ||
      src.num_fields < 1 || src.field_data[0] == nullptr)
    return Status::kBadAxes;
  for (int k = 0; k < src.rank; ++k)
    if (src.axes[k].n < 2 || !(src.axes[k].max > src.axes[k].min)) return Status::kBadAxes;
  const std::size_t P = fit_num_points(src, fit_axis);
  if (buf_len < 3 * P) return Status::kBadSize;

  // Strides of the source.
  std::size_t stride[tables::kMaxRank]{};
  std::size_t s = 1;
  for (int k = src.rank - 1; k >= 0; --k) {
    stride[k] = s;
    s *= src.axes[k].n;
  }
  const tables::Axis& fa = src.axes[fit_axis];
  const std::uint32_t nf = fa.n;
  const float h = fa.step();
  float samples[1024];
  if (nf > 1024) return Status::kBadAxes;

  // Iterate the remaining axes in order (last fastest) with a counter.
  std::uint32_t idx[tables::kMaxRank]{};
  for (std::size_t p = 0; p < P; ++p) {
    std::size_t base = 0;
    for (int k = 0; k < src.rank; ++k)
      if (k != fit_axis) base += idx[k] * stride[k];
    for (std::uint32_t i = 0; i < nf; ++i) samples[i] = raw_at(src, base + i * stride[fit_axis]);
    const Parabola q = fit_samples(samples, 1, nf, fa.min, h);
    buf[p] = q.v0;
    buf[P + p] = q.u0;
    buf[2 * P + p] = q.a;
    for (int k = src.rank - 1; k >= 0; --k) {
      if (k == fit_axis) continue;
      if (++idx[k] < src.axes[k].n) break;
      idx[k] = 0;
    }
  }

  tables::TableView v{};
  v.subsystem = id;
  v.v_des_mps = src.v_des_mps;
  v.rank = static_cast<std::uint8_t>(src.rank - 1);
  v.num_fields = 3;
  int j = 0;
  for (int k = 0; k < src.rank; ++k)
    if (k != fit_axis) v.axes[j++] = src.axes[k];
  for (int f = 0; f < 3; ++f) {
    v.fields[f] = tables::FieldDesc{};
    v.field_data[f] = buf + f * P;
  }
  *out = v;
  return Status::kOk;
}

}  // namespace stride::core::policy
