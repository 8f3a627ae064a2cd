#pragma once
/// @file
/// Standing balance from two 2-D policies (paper VI): one per horizontal axis
/// over {c, cdot}, origin midway between the feet, world axes (x forward,
/// y left; no mirror), cost tau_x^2 + tau_y^2 + x^2 + y^2 (eq. 42). The axes
/// are decoupled, so there is no decision state: each policy's control is read
/// directly. Output: the desired horizontal CoM acceleration from the LIPM,
/// cddot = omega^2 c + tau/(m h). Immutable after build(); step() is RT-safe.

#include "stride/core/policy/grid.h"
#include "stride/core/status.h"
#include "stride/core/tables/table.h"
#include "stride/tables/constants.h"

namespace stride::core::policy {

struct StandingConfig {
  double mass_kg = stride::tables::kMass_kg;
  double lipm_height_m = stride::tables::kLipmHeight_m;
  double omega_sq_1ps2 = stride::tables::kOmegaSq_1ps2;
};

struct StandingInputs {
  double c_m[2]{};       ///< CoM horizontal position relative to the midpoint of the feet (world x, y)
  double cdot_mps[2]{};  ///< CoM horizontal velocity
};

struct StandingOutputs {
  Status status = Status::kNotReady;
  double cddot_des_mps2[2]{};  ///< desired horizontal CoM acceleration
  double tau_y_Nm = 0.0;       ///< sagittal control (LIPM sign convention)
  double tau_x_Nm = 0.0;       ///< coronal control
  float value_x = 0.0f;        ///< sagittal policy's value at the state
  float value_y = 0.0f;        ///< coronal policy's value
  bool out_of_range = false;   ///< a state left a table's grid (clamped)
};

class StandingController {
 public:
  /// stand_x: kStandX {c_x, cdot_x} -> V, tau_y; stand_y: kStandY {c_y, cdot_y} -> V, tau_x.
  [[nodiscard]] static Status build(const tables::TableView& stand_x, const tables::TableView& stand_y,
                                    const StandingConfig& config, StandingController* out) noexcept;
  /// One cycle: kOk, kOutOfRange (clamped, outputs valid), kNonFinite (outputs zero), kNotReady.
  [[nodiscard]] Status step(const StandingInputs& in, StandingOutputs& out) const noexcept;
  [[nodiscard]] bool ready() const noexcept { return ready_; }

 private:
  GridTable<2> x_, y_;
  StandingConfig cfg_{};
  bool ready_ = false;
};

}  // namespace stride::core::policy
