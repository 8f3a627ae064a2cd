#pragma once
/// @file
/// Table specifications for the DP generator `stride-dp`.
///
/// A spec is a human-readable JSON file in tables/specs/ (see tables/README.md);
/// every number may be written plainly or as {"value": x, "why": "..."}, and every
/// grid axis as {"min": a, "max": b, "n": k, "why": "..."}. parse_spec() turns it
/// into the structs below; the structs can also be filled in code (tests, the
/// policy helper's in-process tables). Host code: exceptions allowed (std::runtime_error
/// on a bad spec), heap allowed. Units are in the names; frames as in DESIGN.md section 3.

#include <cstdint>
#include <string>
#include <vector>

#include "stride/tables/constants.h"

namespace stride::dp {

/// One evenly spaced grid axis, n >= 2 points on [min, max] inclusive.
struct AxisSpec {
  double min = 0.0;
  double max = 0.0;
  int n = 0;
  [[nodiscard]] double step() const { return n > 1 ? (max - min) / (n - 1) : 0.0; }
  [[nodiscard]] double at(int i) const { return min + step() * i; }
};

/// Physical constants of the walking model. Defaults are tables/constants.h; a spec
/// may override a value (the ground-truth tests use huge torque bounds, for example).
struct ModelSpec {
  double mass_kg = stride::tables::kMass_kg;
  double gravity_mps2 = stride::tables::kGravity_mps2;
  double lipm_height_m = stride::tables::kLipmHeight_m;
  double discount_half_life_s = stride::tables::kDiscountHalfLife_s;
  [[nodiscard]] double omega_sq() const { return gravity_mps2 / lipm_height_m; }
  /// Discount factor for one DP step of dt_s seconds: 0.5^(dt / half-life).
  [[nodiscard]] double discount(double dt_s) const;
};

/// How the parabolic fits place the vertex (paper IV-A-2).
enum class FitVertex : std::uint8_t {
  kGridMin = 0,     ///< the paper: vertex at the grid minimum, second difference around it
  kThreePoint = 1,  ///< vertex of the parabola through the minimum and its two neighbours
};

/// Options for a parabolic-fit table derived from a single-support or swing table.
struct FitSpec {
  bool enabled = true;
  FitVertex vertex = FitVertex::kGridMin;
  double min_curvature = 1e-3;  ///< value units per m^2; keeps every parabola convex
};

/// Shared numerical options of one DP problem.
struct NumericsSpec {
  double dt_s = 0.01;         ///< DP time step; the time axes must be spaced by dt_s
  int n_controls = 11;        ///< candidate controls, evenly spaced on [-max, max]
  int refine_iterations = 1;  ///< parabolic refinements of the best candidate (0: none)
  double fall_value = 20.0;   ///< absorbing value of any state that leaves the grid
};

/// Stance subsystem (sagittal s or coronal r): single support {c, cdot, t_td, p_td}
/// and double support {c, cdot, t_t}. Dynamics (eq. 23/26): single support
/// cddot = omega^2 c + tau/(m h), double support cddot = tau/(m h).
/// Stage cost per second: w_tau tau^2 + w_pos (c - pos_ref)^2 + w_vel (cdot - vel_ref)^2.
/// Touchdown at t_td = 0: c -> mirror*(c - p_td), cdot -> mirror*cdot (mirror = +1
/// sagittal, -1 coronal), plus touchdown_penalty, enters double support at
/// nominal_ds_s. Lift-off at t_t = 0 enters single support at nominal_ss_s with
/// p_td free (value = min over the p_td grid).
struct StanceSpec {
  enum class Plane : std::uint8_t { kSagittal = 0, kCoronal = 1 } plane = Plane::kSagittal;
  std::string name;  ///< blob name stem, e.g. "sagittal" or "coronal"
  ModelSpec model;
  NumericsSpec num;
  AxisSpec c_m, cdot_mps;                  ///< shared by single and double support
  AxisSpec t_td_s;                         ///< single support time until touchdown, step = dt_s
  AxisSpec p_td_m;                         ///< x_td (sagittal) or y_td (coronal, mirrored frame)
  AxisSpec t_t_s;                          ///< double support time until lift-off, step = dt_s
  double cop_max_m = 0.10;                 ///< |tau| <= cop_max * m g in single support
  double ds_cop_max_m = 0.10;              ///< double support: |cddot| <= g cop / h
  double w_tau = 1.5e-5;                   ///< per (N m)^2 s
  double w_pos = 0.0, pos_ref_m = 0.0;     ///< per m^2 s
  double w_vel = 10.0, vel_ref_mps = 0.0;  ///< per (m/s)^2 s
  double nominal_ds_s = stride::tables::kDoubleSupport_s;
  double nominal_ss_s = stride::tables::kSingleSupport_s;
  /// One-sided touchdown cost td_weight * max(0, td_min_m - p_td)^2 (value units),
  /// the coronal minimum step width that keeps the legs apart. 0 disables.
  double td_weight = 0.0, td_min_m = 0.0;
  /// Leg reach (the LIPM has no kinematics): a foot-to-CoM distance d beyond
  /// reach_m costs w_reach (|d| - reach_m)^2 per second for the stance leg (c in
  /// single support; c from the leading foot in double support) and, at
  /// touchdown, w_reach_td (|d| - reach_m)^2 once for the leading leg (d = p_td - c)
  /// and for the trailing leg at the nominal lift-off (d = c + cdot nominal_ds_s,
  /// from the old stance foot). reach_m <= 0 disables.
  double reach_m = 0.0;
  double w_reach = 0.0;           ///< per m^2 s
  double w_reach_td = 0.0;        ///< value units per m^2
  std::vector<double> v_des_mps;  ///< sagittal: one table set per v_des (vel_ref); empty: one set
  int store_every_t = 1;          ///< store every k-th t_td layer in the blob (size budget)
  int store_every_p = 1;          ///< store every k-th p_td point in the blob
  FitSpec fit;
};

/// Swing subsystem x, y or z: {e, edot, t_td} with e = p_w - target (x, y) or
/// e = p_wz (z). Control: foot acceleration. Cost per second:
/// w_acc a^2 + w_pos (e - pos_ref)^2. Terminal constraint e = 0 at t_td = 0 and the
/// terminal cost w_touchdown_vel edot^2 there (the foot's touchdown velocity, x and y;
/// the impact velocity, z); for t_td <= analytic_below_s an analytic (exact discrete LQ,
/// unbounded) controller.
struct SwingSpec {
  enum class Axis : std::uint8_t { kX = 0, kY = 1, kZ = 2 } axis = Axis::kX;
  std::string name;
  ModelSpec model;
  NumericsSpec num;
  AxisSpec e_m, edot_mps, t_td_s;
  double acc_max_mps2 = 50.0;
  double w_acc = 2e-3;  ///< per (m/s^2)^2 s
  double w_pos = 0.0, pos_ref_m = 0.0;
  double w_touchdown_vel = 0.0;  ///< value units per (m/s)^2 of the velocity at touchdown
  double analytic_below_s = 0.03;
  /// Interpolate only the residual V - V_LQ between grid points, where V_LQ is the exact
  /// unbounded discrete LQ value (a quadratic per t_td layer). Near touchdown V grows
  /// like e^2 / t_td^3 and plain multilinear interpolation overestimates it by more than
  /// its own size on a 0.05 m grid; the residual is zero wherever the acceleration bound
  /// is inactive. false: plain interpolation of V (for the refinement-rate test).
  bool residual_lq = true;
  int store_every_t = 1;
  FitSpec fit;  ///< swing x, y only: fit over e at each (edot, t_td)
};

/// Standing 2-D policy {c, cdot}, origin midway between the feet (paper VI, eq. 42):
/// cost per second w_tau tau^2 + w_pos c^2 + w_vel cdot^2, LIPM dynamics, |tau| <=
/// cop_max * m g (the two-foot support polygon).
struct StandSpec {
  enum class Axis : std::uint8_t { kX = 0, kY = 1 } axis = Axis::kX;
  std::string name;
  ModelSpec model;
  NumericsSpec num;
  AxisSpec c_m, cdot_mps;
  double cop_max_m = 0.10;
  double w_tau = 1.5e-5, w_pos = 100.0, w_vel = 0.0;
};

/// Which solver runs the DP.
enum class Method : std::uint8_t {
  kFast = 0,          ///< backward induction along t_td/t_t, outer iteration over steps (default)
  kRandomAction = 1,  ///< the paper's value iteration: best vs one random action per point per sweep
};

/// Solver options (not part of the spec hash: both solvers give the same table).
struct SolverOptions {
  Method method = Method::kFast;
  int threads = 0;           ///< 0: std::thread::hardware_concurrency()
  double tol = 1e-4;         ///< stop when max |dV| per outer iteration (sweep) < tol
  int max_iterations = 200;  ///< outer iterations (fast) ; sweeps = max_iterations * 100 (random)
  int ra_quiet_sweeps = 30;  ///< random action: consecutive sweeps below tol to stop
  std::uint64_t seed = 1;    ///< random action: seed of the deterministic action draw
  bool verbose = false;      ///< print convergence to stderr
};

/// A parsed spec file: exactly one of the members is used, per `kind`.
struct Spec {
  enum class Kind : std::uint8_t { kStance, kSwing, kStand } kind = Kind::kStance;
  StanceSpec stance;
  SwingSpec swing;
  StandSpec stand;
  std::uint64_t hash = 0;      ///< FNV-1a 64 of the effective spec (canonical JSON dump)
  std::string canonical_json;  ///< the effective spec, all defaults filled in
};

/// Parse a spec from JSON text (the strict reader of drivers/json_reader.h: unknown
/// keys refused, types checked). Throws std::runtime_error
/// "spec:<line>:<column>: <json pointer>: <what>".
[[nodiscard]] Spec parse_spec(const std::string& json_text);
/// Read and parse a spec file; errors name the file instead of "spec".
[[nodiscard]] Spec load_spec_file(const std::string& path);

/// FNV-1a 64-bit hash of bytes (spec hash, cache keys).
[[nodiscard]] std::uint64_t fnv1a64(const void* data, std::size_t size,
                                    std::uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace stride::dp
