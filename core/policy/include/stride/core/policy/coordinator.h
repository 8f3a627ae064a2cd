#pragma once
/// @file
/// The ICS coordinator (paper II-B and IV-A-2, DESIGN.md section 4): chooses the
/// touchdown time and place (single support) or the lift-off time (double
/// support) from the subsystems' value functions, then reads each subsystem's
/// control from its policy at that decision.
///
/// Shape (STYLE.md, model/workspace): an immutable Coordinator (validated
/// table views + config, built once by Coordinator::build), a
/// CoordinatorWorkspace (per-cycle scratch, fixed size) and
///   Status Coordinator::step(inputs, workspace, outputs) const
/// which is real-time safe: no heap, no exceptions, no OS calls, bounded time.
///
/// Frames. The caller works "world-side": a heading frame (x forward, y left,
/// z up, yaw-aligned with the walking direction) whose origin is the stance
/// foot (in double support: the foot that will be stance next, i.e. the foot
/// that touched down last). The coordinator mirrors the coronal axis itself:
/// internally y_m = s * y with s = -1 when the left foot is stance and s = +1
/// when the right foot is stance, so that +y_m always points from the stance
/// foot toward the swing side, as the coronal and swing-y tables expect. All
/// outputs are converted back to world-side. Torques use the LIPM sign
/// convention of the tables (cddot_x = omega^2 c_x + tau_y/(m h), cddot_y =
/// omega^2 c_y + tau_x/(m h)), not the right-hand rule.
///
/// Stance switch (the caller's job, e.g. the walker or firmware): at touchdown
/// the swing foot becomes the stance foot (flip `stance`, shift the origin:
/// c <- c - p_swing); at lift-off the old stance foot becomes the swing foot.

#include <array>
#include <cstdint>

#include "stride/core/legs.h"
#include "stride/core/policy/fit.h"
#include "stride/core/policy/grid.h"
#include "stride/core/status.h"
#include "stride/core/tables/table.h"
#include "stride/tables/constants.h"

namespace stride::core::policy {

inline constexpr int kMaxSagittalTables = 8;  ///< v_des variants held at once
inline constexpr int kMaxTdSamples = 128;     ///< t_td (or t_t) samples of the 1-D search

/// The sagittal tables for one v_des.
struct SagittalSet {
  tables::TableView single;  ///< kSagittalSingle {c_x, cdot_x, t_td, x_td} -> V, tau_y
  tables::TableView dbl;     ///< kSagittalDouble {c_x, cdot_x, t_t} -> V, tau_y
  tables::TableView fit;     ///< kFitSagittal {c_x, cdot_x, t_td} -> v0, x0, a
};

/// Every table the coordinator reads (non-owning; the storage must outlive the Coordinator).
struct PolicyTables {
  std::array<SagittalSet, kMaxSagittalTables> sagittal{};
  int num_sagittal = 0;
  tables::TableView coronal_single;  ///< kCoronalSingle {c_y, cdot_y, t_td, y_td} (mirrored)
  tables::TableView coronal_double;  ///< kCoronalDouble {c_y, cdot_y, t_t}
  tables::TableView coronal_fit;     ///< kFitCoronal {c_y, cdot_y, t_td}
  tables::TableView swing_x;         ///< kSwingX {p_wx - x_td, pdot_wx, t_td} -> V, pddot_wx
  tables::TableView swing_y;         ///< kSwingY {p_wy - y_td, pdot_wy, t_td} (mirrored)
  tables::TableView swing_z;         ///< kSwingZ {p_wz, pdot_wz, t_td}
  tables::TableView swing_x_fit;     ///< kFitSwingX {pdot_wx, t_td} -> v0, e0, a
  tables::TableView swing_y_fit;     ///< kFitSwingY {pdot_wy, t_td}
};

/// Tunables. Defaults: the model constants of tables/constants.h.
struct CoordinatorConfig {
  double mass_kg = stride::tables::kMass_kg;
  double lipm_height_m = stride::tables::kLipmHeight_m;
  double omega_sq_1ps2 = stride::tables::kOmegaSq_1ps2;
  /// Below this time to touchdown the swing axes use the analytic terminal
  /// controller (minimum-effort cubic) instead of their tables (paper IV-A-1).
  double swing_terminal_s = 0.03;
  /// W6 diagonal (value units per (m/s^2)^2 s) for the analytic terminal value;
  /// should equal the swing tables' effort weights.
  std::array<double, 3> swing_effort_weight{2e-3, 2e-3, 1e-3};  // tables/specs/swing_*.json w_acc
  /// Foot velocity at touchdown the analytic controller aims for (m/s, x y z).
  std::array<double, 3> swing_touchdown_velocity_mps{0.0, 0.0, 0.0};
  /// Per axis: leave the touchdown velocity free (minimum-effort with only
  /// p = target, as the swing DP's terminal constraint) instead of aiming for
  /// swing_touchdown_velocity_mps.
  std::array<bool, 3> swing_free_touchdown_velocity{false, false, false};
  /// The analytic terminal value is capped here (value units): the swing DP's
  /// absorbing fall value (tables/specs/swing_*.json fall_value), which also
  /// caps the tables' own values. <= 0: no cap.
  double swing_terminal_value_cap = 20.0;
  /// Shortest horizon the analytic controller divides by (s).
  double swing_min_horizon_s = 0.5 * stride::tables::kControlPeriod_s;
  /// (kFits) Number of t_td samples of the coarse search; 0 = the stance fit's t_td grid.
  /// (kTableScan samples the tables' own t_td nodes, see `search`.)
  int num_td_samples = 0;
  /// Number of t_t samples in double support; 0 = 4 per grid step of the double tables.
  int num_dt_samples = 0;
  /// Refinement of the coarse t_td (kFits) / t_t (double support) minimum. kParabolic: vertex of the
  /// parabola through the minimum and its neighbours (smooth in the state, so
  /// t_td* counts down smoothly instead of sticking to grid layers);
  /// kSubsample: refine_subdivisions sub-samples on each side, exact for the
  /// fits (piecewise linear in t), so t* tends to stick to layers.
  enum class Refine : std::uint8_t { kParabolic = 0, kSubsample = 1 };
  Refine refine = Refine::kParabolic;
  /// kParabolic: the refined t is kept only if the fitted sum there is at most
  /// this much (value units) above the best sample's (kTableScan with
  /// scan_refine: the exact summed tables' value; this bounds its excess).
  double refine_accept = 0.005;
  int refine_subdivisions = 8;
  /// (kFits) Pattern-search iterations polishing x_td and y_td on the full 4-D tables
  /// (0 = off). The parabolic fits are local (curvature at the minimum) while
  /// the stance values are strongly asymmetric in x_td (a steep wall toward
  /// short steps, a gentle slope toward long ones): without the polish the sum
  /// with the swing value lands on too-short steps (point-mass walker: 0.42
  /// instead of 0.47 m/s on the same tables). Each iteration is 4 lookups.
  int polish_iterations = 6;
  /// (kFits) Before the polish, evaluate every x_td and y_td grid node of the full
  /// tables at t_td* (about 2 (n_x + n_y) lookups) and start from the best.
  bool node_scan = false;
  /// (kFits) First pattern-search step, in grid steps of the x_td / y_td axes.
  double polish_initial_step = 3.0;
  /// (kFits) The fitted sum's lowest local minima over t_td re-ranked on the full tables
  /// (x_td, y_td polished with candidate_polish_iterations each); 1 = off.
  int num_candidates = 3;
  int candidate_polish_iterations = 2;
  /// (kFits) Also evaluate the full tables at every n-th t_td sample (at the fits'
  /// x_td*(t), y_td*(t)) when re-ranking; 0 = off.
  int true_scan_stride = 2;
  /// transition_due when the chosen t_td / t_t is at or below this (s).
  double transition_threshold_s = 0.5 * stride::tables::kControlPeriod_s;
  /// How the single-support decision is searched.
  /// - kTableScan (default): the exact minimum of the interpolated sum of the
  ///   five FULL tables over the t_td samples (see scan_* below). At each t_td
  ///   sample, x_td enters only V_s + V_x and y_td only V_r + V_y, each a
  ///   piecewise-linear function of its decision (multilinear tables), so its
  ///   minimum is at a breakpoint: a node of the x_td (y_td) axis or a point
  ///   where the swing shift p - x_td is a node of the swing table's e axis;
  ///   every breakpoint is evaluated (below swing_terminal_s the swing value is
  ///   the analytic parabola: minimised exactly per x_td cell). Between two
  ///   t_td nodes of the tables every such minimum is concave in t_td, so on
  ///   the tables' t_td nodes the scan is the global minimum of the summed
  ///   tables (the brute force of proof (a) can only be equal or worse there).
  ///   Fixed work per cycle: no iteration count depends on the state.
  /// - kFits: the paper's method (IV-A-2): sums of the parabolic fits give
  ///   x_td*(t), y_td*(t), then the candidate re-ranking, refinement and
  ///   polish configured above (num_candidates, true_scan_stride,
  ///   polish_iterations, node_scan). Kept for comparison and as a cheaper mode.
  /// Both fill the per-t output arrays (kTableScan: the full-table values at
  /// the scan's x_td*(t), y_td*(t); kFits: the fits').
  enum class Search : std::uint8_t { kTableScan = 0, kFits = 1 };
  Search search = Search::kTableScan;
  /// kTableScan: extra t_td samples inside the analytic terminal region
  /// [0, swing_terminal_s) at this spacing (s), plus swing_terminal_s itself
  /// (where the swing values switch to the tables); <= 0: only the table nodes.
  double scan_terminal_step_s = 0.005;
  /// kTableScan: after the scan, the parabola through the best sample and its
  /// neighbours gives a refined t_td (the scan's value there is evaluated
  /// exactly and kept only if at most refine_accept above the best sample),
  /// so that t_td* can count down between table layers. false: t_td* is
  /// always a scan sample (the minimum of the summed tables).
  bool scan_refine = true;
  /// kTableScan: prefetch the table rows the scan will read before it starts
  /// (a hint: results are identical either way). The tables of a phase go cold
  /// while the other phase runs; the prefetches overlap the misses of the
  /// phase-change cycles instead of taking them one after the other.
  bool prefetch = true;
  /// kTableScan: value units added to a touchdown place beyond the reach bound
  /// (CoordinatorInputs::max_step_ahead_of_com_m).
  double reach_penalty = 100.0;
};

using ::stride::core::Phase;  ///< stride/core/legs.h (kFlight is not a coordinator phase)
using ::stride::core::Side;

/// One cycle's inputs, world-side (heading frame, origin at the stance foot).
struct CoordinatorInputs {
  Phase phase = Phase::kDoubleSupport;
  Side stance = Side::kLeft;       ///< stance foot (double support: the next stance foot)
  int sagittal_index = 0;          ///< which SagittalSet (v_des); may change any cycle
  double c_m[2]{};                 ///< CoM horizontal position relative to the stance foot (x, y)
  double cdot_mps[2]{};            ///< CoM horizontal velocity
  double p_swing_m[3]{};           ///< swing foot relative to the stance foot, z = height (single support)
  double pdot_swing_mps[3]{};      ///< swing foot velocity (single support)
  /// Double support only: time since touchdown (s); < 0 = unknown (the t_t
  /// search then spans the whole t_t axis every cycle). The tables price a
  /// double support that counts t_t down from at most the axis top (0.2 s);
  /// a receding search that re-picks the top edge every cycle would wait
  /// forever. Given the elapsed time, t_t* is searched over
  /// [0, max(0, t_t_max - time_in_phase_s)], so double support ends within
  /// t_t_max of touchdown whatever the tables prefer.
  double time_in_phase_s = -1.0;
  /// Single support, kTableScan: x_td is searched only up to this far ahead of
  /// the CoM's predicted place at each t_td sample (LIPM to second order,
  /// c + cdot t + omega^2 c t^2 / 2; m); places beyond it cost reach_penalty
  /// more. <= 0: no bound. Why: the 0.0-0.63 m/s tables allow steps the leg
  /// cannot reach (x_td to 0.65 m): after a 20 N s forward push at left
  /// lift-off the search put the foot 0.26 m ahead of the CoM, the swing knee
  /// straightened at 15 rad/s and the supervisor tripped. The caller schedules
  /// it (the fast tables' grid already keeps the steps within reach).
  double max_step_ahead_of_com_m = 0.0;
  /// Single support: the sagittal touchdown-place latch; <= 0: off. Once t_td*
  /// is below latch_x_td_below_s (s), x_td* is held and the swing foot's x
  /// follows the analytic terminal controller to it over max(the held time
  /// left, t_td*): t_td* can recede at a terminal scan sample while x_td* still
  /// moves forward. The coordinator keeps no state: the caller passes the held
  /// place back (from CoordinatorOutputs::x_td_latched, x_td_m and
  /// latched_t_td_s) for the rest of the swing, with its clock's now_s.
  double latch_x_td_below_s = 0.0;
  bool latched_x_td_valid = false;  ///< a place is held (an earlier cycle of this swing)
  double latched_x_td_m = 0.0;      ///< the held x_td (latched_x_td_valid)
  double latched_t_td_s = 0.0;      ///< the held touchdown time, on the caller's clock (latched_x_td_valid)
  double now_s = 0.0;               ///< this cycle's time, on the caller's clock (the latch only)
};

/// Values of the five subsystems (double support: sagittal, coronal only).
struct SubsystemValues {
  float sagittal = 0.0f;
  float coronal = 0.0f;
  float swing_x = 0.0f;
  float swing_y = 0.0f;
  float swing_z = 0.0f;
  [[nodiscard]] float total() const noexcept { return sagittal + coronal + swing_x + swing_y + swing_z; }
};

/// Out-of-range bits (a state left a table's grid and was clamped).
enum OutOfRangeBit : std::uint8_t {
  kOorSagittal = 1, kOorCoronal = 2, kOorSwingX = 4, kOorSwingY = 8, kOorSwingZ = 16,
};

/// One cycle's outputs, world-side.
struct CoordinatorOutputs {
  Status status = Status::kNotReady;
  Phase phase = Phase::kDoubleSupport;
  double cddot_des_mps2[2]{};        ///< desired horizontal CoM acceleration (LIPM)
  double pddot_swing_des_mps2[3]{};  ///< desired swing-foot acceleration (zero in double support)
  double tau_x_Nm = 0.0;             ///< coronal control (LIPM sign convention), world-side
  double tau_y_Nm = 0.0;             ///< sagittal control
  double t_decision_s = 0.0;         ///< t_td* (single) or t_t* (double support)
  double x_td_m = 0.0;               ///< x_td* relative to the stance foot (single support)
  double y_td_m = 0.0;               ///< y_td* world-side, relative to the stance foot
  bool transition_due = false;       ///< t_decision <= transition threshold: touch down / lift off now
  bool terminal_swing = false;       ///< the analytic terminal swing controller is active
  /// x_td_m is the held place (CoordinatorInputs::latch_x_td_below_s), held
  /// until the touchdown time latched_t_td_s (the inputs' clock).
  bool x_td_latched = false;
  double latched_t_td_s = 0.0;
  std::uint8_t out_of_range = 0;     ///< OutOfRangeBit mask
  SubsystemValues values;            ///< each subsystem's value at the decision (full tables)
  /// The 1-D search, for plots (paper Fig. 4): per t sample (ascending, not
  /// necessarily evenly spaced), the value of each subsystem at x_td*(t),
  /// y_td*(t) and their sum: kTableScan: the full tables' values at the exact
  /// per-t minimisers (t samples = the tables' t_td nodes plus the terminal
  /// samples); kFits: the fits' values at the fits' vertices.
  int num_samples = 0;
  std::array<float, kMaxTdSamples> t_s{};
  std::array<float, kMaxTdSamples> total_value{};
  std::array<float, kMaxTdSamples> v_sagittal{};
  std::array<float, kMaxTdSamples> v_coronal{};
  std::array<float, kMaxTdSamples> v_swing_x{};
  std::array<float, kMaxTdSamples> v_swing_y{};
  std::array<float, kMaxTdSamples> v_swing_z{};
  std::array<float, kMaxTdSamples> x_td_star_m{};  ///< world-side
  std::array<float, kMaxTdSamples> y_td_star_m{};  ///< world-side
};

inline constexpr int kMaxScanNodes = 96;  ///< nodes of a decision (x_td, y_td) or swing shift axis (kTableScan)

/// Per-cycle scratch (fixed size). One per thread that calls step().
struct CoordinatorWorkspace {
  std::array<Parabola, kMaxTdSamples> fit_s{}, fit_r{}, fit_x{}, fit_y{};
  std::array<float, kMaxTdSamples> vz{};
  /// kTableScan: per decision axis (0 = x_td, 1 = y_td), the breakpoints of one
  /// cycle (they depend on the swing-foot position only) and one t sample's
  /// value profiles. Internal to Coordinator::step.
  struct ScanAxis {
    int n_u = 0;                                   ///< decision-axis nodes
    int e0 = 0, ne = 0;                            ///< swing e nodes used: e0 .. e0 + ne - 1
    int nb = 0;                                    ///< e-node breakpoints inside the decision range
    std::array<std::uint8_t, kMaxScanNodes> ie{};  ///< per decision node: swing e index - e0
    std::array<float, kMaxScanNodes> fe{};         ///< and fraction
    std::array<std::uint8_t, kMaxScanNodes> bi{};  ///< per breakpoint: swing e index - e0
    std::array<std::uint8_t, kMaxScanNodes> bj{};  ///< decision-axis cell
    std::array<float, kMaxScanNodes> bf{};         ///< and fraction
    std::array<float, kMaxScanNodes> stance{};     ///< V_s (V_r) at the decision nodes, between t nodes
    std::array<float, kMaxScanNodes> bounded{};    ///< the stance row with the reach penalty (x only)
    std::array<float, kMaxScanNodes> swing{};      ///< V_x (V_y) at the swing e nodes e0..
    std::array<int, 2> node_idx{-1, -1};           ///< t nodes of the two cached stance rows
    std::array<std::array<float, kMaxScanNodes>, 2> node_row{};  ///< V_s (V_r) at a t node
  };
  std::array<ScanAxis, 2> scan{};
};

/// The coordinator: immutable after build().
class Coordinator {
 public:
  Coordinator() = default;

  /// Validates every table (rank, fields, matching grids) and precomputes the
  /// sample grids. Not RT (call at start-up); no heap.
  [[nodiscard]] static Status build(const PolicyTables& tables, const CoordinatorConfig& config,
                                    Coordinator* out) noexcept;

  /// One cycle. Returns kOk, kOutOfRange (some state clamped to a grid edge:
  /// outputs valid, see outputs.out_of_range), kInvalidArgument (bad sagittal
  /// index), kNonFinite (non-finite input or output: outputs zeroed), or
  /// kNotReady (not built). outputs.status holds the same. RT-safe.
  [[nodiscard]] Status step(const CoordinatorInputs& in, CoordinatorWorkspace& ws,
                            CoordinatorOutputs& out) const noexcept;

  /// Index of the sagittal set whose v_des is nearest to v_des_mps (0 if none).
  [[nodiscard]] int sagittal_index_for(double v_des_mps) const noexcept;
  [[nodiscard]] int num_sagittal() const noexcept { return num_sagittal_; }
  [[nodiscard]] float sagittal_v_des(int i) const noexcept { return sag_[i].single.view().v_des_mps; }
  [[nodiscard]] bool ready() const noexcept { return ready_; }
  [[nodiscard]] const CoordinatorConfig& config() const noexcept { return cfg_; }

  /// The summed value of the five subsystems on the FULL tables at a decision,
  /// mirrored internal frame (for tests and tools; RT-safe).
  struct MirroredState {
    float cx, vx, cy, vy, px, vpx, py, vpy, pz, vpz;
  };
  [[nodiscard]] SubsystemValues full_values(int sagittal_index, const MirroredState& s, float t_td, float x_td,
                                            float y_td, std::uint8_t* oor = nullptr) const noexcept;
  /// The mirrored internal state of an input (y_m = s y).
  [[nodiscard]] static MirroredState mirror(const CoordinatorInputs& in) noexcept;
  /// Decision axis ranges (t_td, x_td, y_td) of the single-support tables.
  [[nodiscard]] float td_min() const noexcept { return td_lo_; }
  [[nodiscard]] float td_max() const noexcept { return td_hi_; }
  [[nodiscard]] float xtd_min(int si) const noexcept { return sag_[si].single.axis_min(3); }
  [[nodiscard]] float xtd_max(int si) const noexcept { return sag_[si].single.axis_max(3); }
  [[nodiscard]] float ytd_min() const noexcept { return cor_single_.axis_min(3); }
  [[nodiscard]] float ytd_max() const noexcept { return cor_single_.axis_max(3); }

  /// The analytic terminal swing controller (t_td < swing_terminal_s): the
  /// minimum-effort cubic from shift e = p - target and velocity v0 to e = 0
  /// (and the touchdown velocity, unless free) in T seconds. Its cost
  /// W6 * integral of a^2 as a parabola in e, and the acceleration to apply now.
  /// axis 0..2 = x, y (mirrored), z (target 0). RT-safe.
  [[nodiscard]] Parabola terminal_parabola(int axis, float v0, float T) const noexcept;
  [[nodiscard]] float terminal_accel(int axis, float e, float v0, float T) const noexcept;

 private:
  struct Sag {
    GridTable<4> single;
    GridTable<3> dbl;
    GridTable<3> fit;
    std::array<AxisPos, kMaxTdSamples> fit_t{};  ///< fit t-axis position of each t_td sample
    std::array<AxisPos, kMaxTdSamples> dbl_t{};  ///< double-table t-axis position of each t_t sample
    std::array<AxisPos, kMaxTdSamples> scan_t{};  ///< single-table t-axis position of each scan sample
  };

  struct Tails {
    float v[3];  ///< value offsets of the analytic terminal controller (continuity at swing_terminal_s)
  };
  [[nodiscard]] float cap(float v) const noexcept;
  [[nodiscard]] Tails tails(const MirroredState& m, bool* oor) const noexcept;
  /// Swing value (full table, or analytic below swing_terminal_s) at shift e.
  [[nodiscard]] float swing_value(int axis, float e, float v, float t, const Tails& tl,
                                  bool* oor) const noexcept;

  Status step_single(const CoordinatorInputs& in, CoordinatorWorkspace& ws, CoordinatorOutputs& out) const noexcept;
  /// kTableScan's search: the minimum (t_td, x_td, y_td mirrored) and the per-t outputs.
  void scan_single(const MirroredState& m, const Sag& S, const Tails& tl, float s, CoordinatorWorkspace& ws,
                   CoordinatorOutputs& out, float* t_best, float* x_best, float* y_best,
                   float reach_m) const noexcept;
  /// kFits' search (the paper's method with re-ranking and polish).
  void fits_single(const MirroredState& m, const Sag& S, const Tails& tl, float s, CoordinatorWorkspace& ws,
                   CoordinatorOutputs& out, bool* oor, float* t_best, float* x_best, float* y_best) const noexcept;
  Status step_double(const CoordinatorInputs& in, CoordinatorWorkspace& ws, CoordinatorOutputs& out) const noexcept;

  CoordinatorConfig cfg_{};
  std::array<Sag, kMaxSagittalTables> sag_{};
  int num_sagittal_ = 0;
  GridTable<4> cor_single_;
  GridTable<3> cor_double_;
  GridTable<3> cor_fit_;
  GridTable<3> swing_[3];      ///< x, y, z
  GridTable<2> swing_fit_[2];  ///< x, y
  std::array<AxisPos, kMaxTdSamples> cor_fit_t_{};
  std::array<AxisPos, kMaxTdSamples> cor_dbl_t_{};
  std::array<AxisPos, kMaxTdSamples> swing_fit_t_[2]{};
  std::array<AxisPos, kMaxTdSamples> swing_z_t_{};
  // kTableScan: the t_td scan samples and their positions on each table's t axis.
  std::array<float, kMaxTdSamples> scan_samples_{};
  std::array<AxisPos, kMaxTdSamples> scan_cor_t_{};
  std::array<AxisPos, kMaxTdSamples> scan_swing_t_[3]{};
  int num_scan_ = 0;
  std::array<float, kMaxTdSamples> td_samples_{};
  std::array<float, kMaxTdSamples> dt_samples_{};
  int num_td_ = 0;
  int num_dt_ = 0;
  float td_lo_ = 0.0f, td_hi_ = 0.0f;
  bool ready_ = false;
};

}  // namespace stride::core::policy
