#pragma once
/// @file
/// Ground truth for the DP: exact discrete-time linear-quadratic solutions of the
/// subsystems without control bounds (DESIGN.md section 3). Host code.

#include <vector>

#include "stride/dp/spec.h"

namespace stride::dp::lq {

/// Minimum discounted cost of a zero-order-hold double integrator (step dt, k steps)
/// from (e0, v0) to e_k = 0 with stage cost dt*gamma^j*(w_acc a_j^2 + w_pos (e_j - ref)^2)
/// and the touchdown cost gamma^k w_td_vel v_k^2 (v_k the velocity at e_k = 0).
/// Solved exactly (KKT). *a0 receives the first control if non-null.
[[nodiscard]] double swing_cost_to_go(double e0, double v0, int k, double dt, double gamma, double w_acc,
                                      double w_pos, double ref, double w_td_vel = 0.0, double* a0 = nullptr);

/// Closed form of the w_pos = 0 case: w d^2 / (dt sum_j gamma^-j (T-(j+1/2)dt)^2), d = e0+v0 T.
[[nodiscard]] double swing_min_energy(double e0, double v0, int k, double dt, double gamma, double w_acc);

/// Infinite-horizon discounted LQ (Riccati) value of the standing problem (no CoP bound):
/// V(c, cdot) for the spec's LIPM and weights.
[[nodiscard]] double stand_value(const StandSpec& s, double c, double cd);

/// Periodic LQ (time-varying Riccati over the step cycle) of a stance problem without
/// torque bounds: value of single support at (c, cdot, t_td, p_td) and of double support.
class StanceLq {
 public:
  StanceLq(const StanceSpec& s, double vel_ref_mps, int cycles = 200);
  [[nodiscard]] double single(double c, double cd, int t_td_steps, double p_td) const;
  [[nodiscard]] double dbl(double c, double cd, int t_t_steps) const;

 private:
  std::vector<double> ss_, ds_;  // per layer: 4x4 (single) / 3x3 (double) quadratic forms, column-major
  int n_ss_ = 0, n_ds_ = 0;
};

}  // namespace stride::dp::lq
