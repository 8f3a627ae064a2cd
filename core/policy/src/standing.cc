#include "stride/core/policy/standing.h"

#include <cmath>

namespace stride::core::policy {

Status StandingController::build(const tables::TableView& stand_x, const tables::TableView& stand_y,
                                 const StandingConfig& config, StandingController* out) noexcept {
  if (out == nullptr || !(config.mass_kg > 0) || !(config.lipm_height_m > 0)) return Status::kInvalidArgument;
  StandingController c;
  Status s = GridTable<2>::make(stand_x, 2, &c.x_);
  if (s != Status::kOk) return s;
  s = GridTable<2>::make(stand_y, 2, &c.y_);
  if (s != Status::kOk) return s;
  c.cfg_ = config;
  c.ready_ = true;
  *out = c;
  return Status::kOk;
}

Status StandingController::step(const StandingInputs& in, StandingOutputs& out) const noexcept {
  out = StandingOutputs{};
  if (!ready_) return out.status = Status::kNotReady;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(in.c_m[i]) || !std::isfinite(in.cdot_mps[i])) return out.status = Status::kNonFinite;
  }
  const float kx[2] = {static_cast<float>(in.c_m[0]), static_cast<float>(in.cdot_mps[0])};
  const float ky[2] = {static_cast<float>(in.c_m[1]), static_cast<float>(in.cdot_mps[1])};
  const Stencil<2> sx = x_.locate(kx);
  const Stencil<2> sy = y_.locate(ky);
  out.value_x = x_.sample(0, sx);
  out.tau_y_Nm = x_.sample(1, sx);
  out.value_y = y_.sample(0, sy);
  out.tau_x_Nm = y_.sample(1, sy);
  const double mh = cfg_.mass_kg * cfg_.lipm_height_m;
  out.cddot_des_mps2[0] = cfg_.omega_sq_1ps2 * in.c_m[0] + out.tau_y_Nm / mh;
  out.cddot_des_mps2[1] = cfg_.omega_sq_1ps2 * in.c_m[1] + out.tau_x_Nm / mh;
  out.out_of_range = sx.out_of_range || sy.out_of_range;
  if (!std::isfinite(out.cddot_des_mps2[0]) || !std::isfinite(out.cddot_des_mps2[1])) {
    out = StandingOutputs{};
    return out.status = Status::kNonFinite;
  }
  return out.status = out.out_of_range ? Status::kOutOfRange : Status::kOk;
}

}  // namespace stride::core::policy
