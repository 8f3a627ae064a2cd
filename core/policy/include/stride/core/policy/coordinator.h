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
#include "stride/core/policy/detail/scan_workspace.h"
#include "stride/core/policy/fit.h"
#include "stride/core/policy/grid.h"
#include "stride/core/policy/terminal_swing.h"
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
  /// transition_due when the chosen t_td / t_t is at or below this (s).
  double transition_threshold_s = 0.5 * stride::tables::kControlPeriod_s;

  /// How the single-support decision is searched (both fill the per-t output
  /// arrays: kTableScan the full tables' values at its x_td*(t), y_td*(t),
  /// kFits the fits').
  /// - kTableScan: the exact minimum of the interpolated sum of the five FULL
  ///   tables. At each t_td sample x_td enters only V_s + V_x and y_td only
  ///   V_r + V_y, each piecewise linear in its decision (multilinear tables),
  ///   so the minimum is at a breakpoint: an x_td (y_td) node or a point where
  ///   the swing shift p - x_td is a node of the swing e axis; every breakpoint
  ///   is evaluated (below the terminal start the analytic swing parabola is
  ///   minimised exactly per cell). Between two t_td nodes each such minimum is
  ///   concave in t_td, so over the tables' t_td nodes the scan is the global
  ///   minimum of the summed tables. Fixed work: no iteration count depends on
  ///   the state.
  /// - kFits: the paper's method (IV-A-2): sums of the parabolic fits give
  ///   x_td*(t), y_td*(t), then the candidate re-ranking, refinement and polish
  ///   of FitsSearch. Kept for comparison and as a cheaper mode.
  enum class Search : std::uint8_t { kTableScan = 0, kFits = 1 };
  Search search = Search::kTableScan;

  /// Refinement of the sampled minimum in t (kFits: t_td; double support: t_t;
  /// kTableScan: only `accept`, see TableScan::refine).
  struct Refinement {
    /// kParabolic: the vertex of the parabola through the minimum and its
    /// neighbours (smooth in the state, so t* counts down instead of sticking
    /// to grid layers); kSubsample: `subdivisions` sub-samples on each side,
    /// exact for the fits (piecewise linear in t), so t* sticks to layers.
    enum class Mode : std::uint8_t { kParabolic = 0, kSubsample = 1 };
    Mode mode = Mode::kParabolic;
    /// A refined t is kept only if its value is at most this much (value units)
    /// above the best sample's.
    double accept = 0.005;
    int subdivisions = 8;
  };
  Refinement refine;

  using TerminalSwing = TerminalSwingConfig;
  TerminalSwing terminal_swing;

  struct TableScan {
    /// Extra t_td samples inside the analytic terminal region [0, start_s) at
    /// this spacing (s), plus start_s itself; <= 0: only the table nodes.
    double terminal_step_s = 0.005;
    /// The vertex of the parabola through the best sample and its neighbours,
    /// evaluated exactly and kept if within Refinement::accept, lets t_td*
    /// count down between table layers. false: t_td* is always a scan sample.
    bool refine = true;
    /// Prefetch the rows the scan will read before it starts (a hint: results
    /// are identical): the misses of a phase's cold tables then overlap.
    bool prefetch = true;
    /// Value units added to a touchdown place beyond the reach bound
    /// (CoordinatorInputs::max_step_ahead_of_com_m).
    double reach_penalty = 100.0;
  };
  TableScan scan;

  struct FitsSearch {
    /// t_td samples of the coarse search; 0 = the stance fit's t_td grid.
    int num_td_samples = 0;
    /// Pattern-search iterations polishing x_td and y_td on the full 4-D
    /// tables (0 = off; 4 lookups each): the fits are local and misjudge the
    /// strongly asymmetric stance values, so steps come out too short without.
    int polish_iterations = 6;
    /// Before the polish, evaluate every x_td and y_td node of the full tables
    /// at t_td* and start from the best.
    bool node_scan = false;
    /// First pattern-search step, in grid steps of the x_td / y_td axes.
    double polish_initial_step = 3.0;
    /// The fitted sum's lowest local minima over t_td re-ranked on the full
    /// tables (x_td, y_td polished with candidate_polish_iterations); 1 = off.
    int num_candidates = 3;
    int candidate_polish_iterations = 2;
    /// Also evaluate the full tables at every n-th t_td sample (at the fits'
    /// x_td*(t), y_td*(t)) when re-ranking; 0 = off.
    int true_scan_stride = 2;
  };
  FitsSearch fits;

  struct DoubleSupport {
    /// t_t samples; 0 = 4 per grid step of the double tables.
    int num_samples = 0;
  };
  DoubleSupport double_support;
};

using ::stride::core::Phase;  ///< stride/core/legs.h (kFlight is not a coordinator phase)
using ::stride::core::Side;

/// One cycle's inputs, world-side (heading frame, origin at the stance foot).
struct CoordinatorInputs {
  Phase phase = Phase::kDoubleSupport;
  Side stance = Side::kLeft;   ///< stance foot (double support: the next stance foot)
  int sagittal_index = 0;      ///< which SagittalSet (v_des); may change any cycle
  double c_m[2]{};             ///< CoM horizontal position relative to the stance foot (x, y)
  double cdot_mps[2]{};        ///< CoM horizontal velocity
  double p_swing_m[3]{};       ///< swing foot relative to the stance foot, z = height (single support)
  double pdot_swing_mps[3]{};  ///< swing foot velocity (single support)
  /// Double support only: time since touchdown (s); < 0 = unknown (the t_t
  /// search then spans the whole t_t axis every cycle). The tables price a
  /// double support that counts t_t down from at most the axis top; given the
  /// elapsed time, t_t* is searched over [0, max(0, t_t_max - time_in_phase_s)],
  /// so that a receding search cannot keep re-picking the top edge.
  double time_in_phase_s = -1.0;
  /// Single support, kTableScan: x_td is searched only up to this far ahead of
  /// the CoM's predicted place at each t_td sample (LIPM to second order,
  /// c + cdot t + omega^2 c t^2 / 2; m); places beyond it cost
  /// TableScan::reach_penalty more, so that the search picks a step the leg can
  /// reach. <= 0: no bound. The caller schedules it (see DECISIONS.md).
  double max_step_ahead_of_com_m = 0.0;
  /// Single support, kTableScan: x_td is searched only up to the swing foot's x
  /// plus this mean speed times t_td (m/s), priced like the reach bound: a foot
  /// just lifted behind cannot cover a fast table's step in what is left of its
  /// swing without the knee over its speed limit. <= 0: no bound.
  double max_swing_speed_mps = 0.0;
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
  kOorSagittal = 1,
  kOorCoronal = 2,
  kOorSwingX = 4,
  kOorSwingY = 8,
  kOorSwingZ = 16,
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
  std::uint8_t out_of_range = 0;  ///< OutOfRangeBit mask
  SubsystemValues values;         ///< each subsystem's value at the decision (full tables)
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

/// Per-cycle scratch (fixed size). One per thread that calls step().
struct CoordinatorWorkspace {
  std::array<Parabola, kMaxTdSamples> fit_s{}, fit_r{}, fit_x{},
      fit_y{};                             ///< kFits: the fits per t_td sample
  std::array<float, kMaxTdSamples> vz{};   ///< kFits: V_z per t_td sample
  std::array<detail::ScanAxis, 2> scan{};  ///< kTableScan: x_td, y_td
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
  [[nodiscard]] SubsystemValues full_values(int sagittal_index, const MirroredState& s, float t_td,
                                            float x_td, float y_td,
                                            std::uint8_t* oor = nullptr) const noexcept;
  /// The mirrored internal state of an input (y_m = s y).
  [[nodiscard]] static MirroredState mirror(const CoordinatorInputs& in) noexcept;
  /// Decision axis ranges (t_td, x_td, y_td) of the single-support tables.
  [[nodiscard]] float td_min() const noexcept { return td_lo_; }
  [[nodiscard]] float td_max() const noexcept { return td_hi_; }
  [[nodiscard]] float xtd_min(int si) const noexcept { return sag_[si].single.axis_min(3); }
  [[nodiscard]] float xtd_max(int si) const noexcept { return sag_[si].single.axis_max(3); }
  [[nodiscard]] float ytd_min() const noexcept { return cor_single_.axis_min(3); }
  [[nodiscard]] float ytd_max() const noexcept { return cor_single_.axis_max(3); }

  /// The config's analytic terminal swing controller (terminal_swing.h). RT-safe.
  [[nodiscard]] Parabola terminal_parabola(int axis, float v0, float T) const noexcept {
    return policy::terminal_parabola(cfg_.terminal_swing, axis, v0, T);
  }
  [[nodiscard]] float terminal_accel(int axis, float e, float v0, float T) const noexcept {
    return policy::terminal_accel(cfg_.terminal_swing, axis, e, v0, T);
  }

 private:
  struct Sag {
    GridTable<4> single;
    GridTable<3> dbl;
    GridTable<3> fit;
    std::array<AxisPos, kMaxTdSamples> fit_t{};   ///< fit t-axis position of each t_td sample
    std::array<AxisPos, kMaxTdSamples> dbl_t{};   ///< double-table t-axis position of each t_t sample
    std::array<AxisPos, kMaxTdSamples> scan_t{};  ///< single-table t-axis position of each scan sample
  };
  /// A single-support decision, mirrored frame.
  struct Decision {
    float t = 0.0f, x = 0.0f, y = 0.0f;
  };
  struct FitsPass;  ///< kFits' search state (search_fits.cc)
  struct ScanPass;  ///< kTableScan's search state (search_scan.cc)

  // build() in steps (coordinator.cc).
  [[nodiscard]] Status make_tables(const PolicyTables& t) noexcept;
  void make_td_samples() noexcept;
  void make_dt_samples() noexcept;
  [[nodiscard]] Status make_scan_samples() noexcept;

  Status step_single(const CoordinatorInputs& in, CoordinatorWorkspace& ws,
                     CoordinatorOutputs& out) const noexcept;
  void swing_controls(const MirroredState& m, const TerminalTails& tl, const Decision& d, bool terminal,
                      float (&acc)[3], float (&val)[3], bool (&oor)[5]) const noexcept;
  Status step_double(const CoordinatorInputs& in, CoordinatorOutputs& out) const noexcept;
  /// Double support's 1-D search over t_t (the per-t outputs); returns t_t*.
  [[nodiscard]] float search_double(const Sag& S, const Stencil<3>& ss, const Stencil<3>& sr,
                                    double time_in_phase_s, CoordinatorOutputs& out) const noexcept;
  [[nodiscard]] float lift_off_cap(const Sag& S, double time_in_phase_s, float* t_top) const noexcept;
  /// kTableScan's search: the minimum and the per-t outputs (search_scan.cc).
  [[nodiscard]] Decision scan_single(const MirroredState& m, const Sag& S, const TerminalTails& tl, float s,
                                     float reach_m, float swing_speed_mps, CoordinatorWorkspace& ws,
                                     CoordinatorOutputs& out) const noexcept;
  /// kFits' search, the paper's method with re-ranking and polish (search_fits.cc);
  /// ORs the out-of-range flags of its stencils into oor[5].
  [[nodiscard]] Decision fits_single(const MirroredState& m, const Sag& S, const TerminalTails& tl, float s,
                                     CoordinatorWorkspace& ws, CoordinatorOutputs& out,
                                     bool (&oor)[5]) const noexcept;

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
