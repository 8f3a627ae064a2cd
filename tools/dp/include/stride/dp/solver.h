#pragma once
/// @file
/// The DP solvers of `stride-dp` as a library (target `stride_dp`), so that tests
/// and other tools can build tables in-process.
///
/// Field convention of every walking/standing table (core/tables/table.h):
/// field 0 = value V, field 1 = policy control (tau_y / tau_x in N m for stance
/// and standing; foot acceleration in m/s^2 for swing). Fit tables: field 0 =
/// vertex value v0, 1 = vertex location u0 (m), 2 = curvature a (V ~ v0 + a (u-u0)^2).
///
/// Axes (first to last; last varies fastest in memory):
///   stance single  {c, cdot, t_td, p_td}    stance double {c, cdot, t_t}
///   swing          {e, edot, t_td}          stand         {c, cdot}
///   stance fit     {c, cdot, t_td}          swing fit     {edot, t_td}
/// The coronal tables live in the mirrored frame (+y from stance foot to swing side).
/// Host code: heap, threads (std::thread) and exceptions allowed.

#include <cstdint>
#include <string>
#include <vector>

#include "stride/dp/owned_table.h"
#include "stride/dp/spec.h"

namespace stride::dp {

/// How a solve converged.
struct SolveReport {
  Method method = Method::kFast;
  int iterations = 0;     ///< outer iterations (fast) or sweeps (random action)
  double residual = 0.0;  ///< last max |dV| between iterations
  bool converged = false;
  double wall_s = 0.0;
  std::uint64_t backups = 0;    ///< Bellman backups (grid point x candidate) evaluated
  std::vector<double> history;  ///< max |dV| per iteration
  [[nodiscard]] std::string summary() const;
};

/// Output of one stance solve (one v_des): full-resolution tables.
struct StanceResult {
  OwnedTable single;  ///< {c, cdot, t_td, p_td} -> V, tau
  OwnedTable dbl;     ///< {c, cdot, t_t} -> V, tau
  SolveReport report;
};

/// Solve a stance problem for velocity reference vel_ref_mps (sagittal: v_des).
[[nodiscard]] StanceResult solve_stance(const StanceSpec& spec, double vel_ref_mps, const SolverOptions& opt);

/// Solve a stance problem for several velocity references in turn, each solve starting
/// from the previous one's values (warm start: fewer outer iterations, same fixed point).
[[nodiscard]] std::vector<StanceResult> solve_stance_set(const StanceSpec& spec,
                                                         const std::vector<double>& vel_refs_mps,
                                                         const SolverOptions& opt);

/// Solve a swing problem (finite horizon: one backward pass, exact for the grid).
[[nodiscard]] OwnedTable solve_swing(const SwingSpec& spec, const SolverOptions& opt,
                                     SolveReport* report = nullptr);

/// Solve a standing problem (infinite horizon, discounted).
[[nodiscard]] OwnedTable solve_stand(const StandSpec& spec, const SolverOptions& opt,
                                     SolveReport* report = nullptr);

/// Parabolic fits of a stance single-support table over its last axis (p_td):
/// {c, cdot, t_td} -> {v0, u0, a}.
[[nodiscard]] OwnedTable fit_stance(const OwnedTable& single, const FitSpec& fit);

/// Parabolic fits of a swing x/y table over its first axis (e): {edot, t_td} -> {v0, u0, a}.
[[nodiscard]] OwnedTable fit_swing(const OwnedTable& swing, const FitSpec& fit);

/// Decimate a table for storage: keep every k-th point of axis `axis` (and its last point
/// when it falls on the stride). Used for the blob size budget.
[[nodiscard]] OwnedTable decimate(const OwnedTable& t, int axis, int every);

/// All tables a spec produces, in blob order, with names (e.g. "sagittal_single_v0.56",
/// "sagittal_double_v0.56", "sagittal_fit_v0.56", "swing_x", "swing_x_fit", "stand_x"),
/// already decimated for storage. Reports go to *reports if given.
[[nodiscard]] std::vector<OwnedTable> build_spec(const Spec& spec, const SolverOptions& opt,
                                                 std::vector<SolveReport>* reports = nullptr);

/// Exact LIPM step over dt with constant control: cddot = omega_sq c + b u.
/// omega_sq = 0 gives the double-support double integrator.
void lipm_step(double omega_sq, double b, double dt, double c, double cd, double u, double* c_next,
               double* cd_next);

}  // namespace stride::dp
