#pragma once
/// @file
/// The DCM step location and timing adaptation planner (Khadiv, Herzog, Moosavian,
/// Righetti, "Walking Control Based on Step Timing Adaptation", IEEE T-RO 2020),
/// behind the gait's StepPlanner seam: each cycle a 5-variable QP (next step place
/// u, tau = exp(omega T), DCM offset b) from the measured DCM, the CoM acceleration
/// of the LIPM with the CoP at the stance foot plus a DCM tracking term (Englsberger
/// et al. 2015), clamped to the foot, and the swing foot's acceleration toward the
/// chosen place and time. Outputs in the ICS coordinator's form
/// (policy::CoordinatorOutputs), so the gait and the low level are unchanged.
///
/// Frames: as core/policy/coordinator.h: heading frame, origin at the stance foot
/// (double support: the next stance foot), y world-side. Internally the coronal axis
/// is mirrored, y_m = s y with s = -1 for a left stance foot and +1 for a right one,
/// so +y_m points from the stance foot toward the swing side.
/// Torques: the coordinator's LIPM sign convention. Single support
/// cddot = omega^2 c + tau/(m h) (tau_y for x, tau_x for y), so tau = -m g r_cop;
/// double support cddot = tau/(m h).
///
/// RT contract: plan() and on_phase_change() use no heap, no exceptions, no locks;
/// the QP is fixed-size with a bounded iteration count.

#include <cstdint>

#include "stride/core/dcm/qp.h"
#include "stride/core/gait/step_planner.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/status.h"
#include "stride/tables/constants.h"

namespace stride::core::dcm {

/// The planner's parameters (plain: every field a number, for the firmware's JSON
/// configuration). Lengths of the step box are relative to the stance foot; the
/// width box is mirrored (toward the swing side), so one box serves both feet.
struct DcmConfig {
  double gravity_mps2 = stride::tables::kGravity_mps2;   ///< g [m/s^2]
  double lipm_height_m = stride::tables::kLipmHeight_m;  ///< h, omega = sqrt(g/h) [m]
  double mass_kg = stride::tables::kMass_kg;             ///< m, for tau [kg]

  double step_time_nominal_s = stride::tables::kSingleSupport_s;  ///< T_nom, single support [s]
  double step_time_min_s = 0.25;  ///< T_min: shortest single support the QP may choose [s]
  double step_time_max_s = 0.60;  ///< T_max: longest [s]
  double double_support_s = stride::tables::kDoubleSupport_s;  ///< nominal double support [s]
  double double_support_min_s = 0.05;                          ///< no lift-off sooner [s]
  /// Longest double support: it is extended from the nominal up to this while the
  /// DCM is farther than double_support_dcm_tolerance_m from its reference and the
  /// CoP is within the support; with the CoP saturated it ends at the minimum [s].
  double double_support_max_s = 0.30;
  double double_support_dcm_tolerance_m = 0.15;  ///< [m]

  double step_width_nominal_m =
      2.0 * stride::tables::kHipHalfWidth_m;  ///< W (mirrored y of the next foot) [m]
  /// The nominal gait's speed per unit of v_des: L = gain v_des (T_nom + T_ds). Above 1
  /// it calibrates for a robot whose steps end sooner than planned (the swing foot meets
  /// the ground before T*), which takes DCM offset from every step [1].
  double nominal_speed_gain = 1.1;
  /// The nominal gait follows v_des at most this fast (0: at once). The nominal
  /// speed starts at 0 (configure()) and moves toward v_des by at most this times
  /// control_period_s per plan() call, so the first steps from rest and the steps
  /// after a speed change grow over several steps [m/s^2].
  double nominal_speed_rate_mps2 = 0.5;
  /// Integral speed correction: each plan() call adds gain (v_nom - cdot_x)
  /// control_period_s to a correction (bounded by speed_correction_max_mps either
  /// way) that is added to the nominal speed, so a steady speed error (a robot whose
  /// DCM gains less per step than the model's) is walked off (0: off) [1/s].
  double speed_integral_gain_1ps = 0.0;
  double speed_correction_max_mps = 0.3;  ///< bound on |correction| [m/s]
  double step_length_min_m = -0.25;       ///< box on u_x [m]
  double step_length_max_m = 0.60;
  double step_width_min_m = 0.12;  ///< box on u_y, mirrored (toward the swing side) [m]
  double step_width_max_m = 0.45;

  /// Cost weights on the squared deviations from nominal (paper eq. 19; the
  /// reactive_planners defaults): u_x, u_y [1/m^2], tau [1], b_x, b_y [1/m^2].
  double weight_step_x = 1.0;
  double weight_step_y = 1.0;
  double weight_tau = 5.0;
  double weight_offset_x = 1000.0;
  double weight_offset_y = 1000.0;

  /// DCM tracking gain k (Englsberger): r_cop = r_nom + (1 + k/omega)(xi - xi_ref) [1/s].
  double dcm_gain_1ps = 3.0;
  double cop_half_length_m = stride::tables::kFootHalfLength_m;  ///< CoP limit, x [m]
  double cop_half_width_m = stride::tables::kFootHalfWidth_m;    ///< CoP limit, y [m]
  /// Within a phase the commanded CoP moves at most this fast per axis, so the stance
  /// torque follows a lagged torque servo instead of jumping from one sole edge to the
  /// other when the QP's active set changes (0: off) [m/s].
  double cop_rate_max_mps = 0.0;

  double swing_height_m = stride::tables::kSwingClearance_m;  ///< apex clearance [m]
  double swing_apex_fraction = 0.5;   ///< apex at this fraction of the chosen step time [1]
  double swing_min_horizon_s = 0.01;  ///< shortest horizon the swing cubics divide by [s]
  /// Per-axis bound on the swing acceleration (tuned; 80 before). A rest-to-rest cubic
  /// over d in T peaks at 6 d / T^2: 21 for the 0.56 m/s nominal swing (0.56 m in 0.4 s),
  /// so the bound binds from about that speed and on late re-plans [m/s^2].
  double swing_max_accel_mps2 = 20.0;
  double swing_terminal_s = 0.03;  ///< terminal_swing flag below this time to touchdown [s]
  /// The descent ends at the height over the stance foot where the last swing met
  /// the ground (a loaded foot sits lower than an unloaded one touches), held to
  /// +- this; 0: at the stance foot's height [m].
  double swing_landing_height_max_m = 0.0;
  /// The descent meets that height at T* moving down this fast, so the contact is
  /// sensed at T* (a foot set down at rest is sensed late or not at all); 0: at
  /// rest [m/s].
  double swing_landing_speed_mps = 0.0;
  /// transition_due when the time left is at or below this [s] (the coordinator's default).
  double transition_threshold_s = 0.5 * stride::tables::kControlPeriod_s;
  /// The swing accelerations are the cubics' means over one control period (held
  /// for a period by the low level) [s].
  double control_period_s = stride::tables::kControlPeriod_s;
  int qp_max_iterations = 20;
};

/// What the last plan() chose (telemetry, tests).
struct DcmDiagnostics {
  QpStatus qp_status = QpStatus::kInvalid;
  int qp_iterations = 0;
  double step_time_s = 0.0;       ///< T* (single support, since lift-off)
  double v_nominal_mps = 0.0;     ///< the nominal gait's speed (v_des, rate-limited, + correction)
  double v_correction_mps = 0.0;  ///< the integral speed correction in it
  double u_m[2]{};                ///< u* mirrored (x, y_m), relative to the stance foot
  double b_m[2]{};                ///< b* mirrored
  double b_nominal_m[2]{};        ///< b_nom mirrored
  double u_nominal_m[2]{};        ///< (L, W) mirrored
  double xi_m[2]{};               ///< measured DCM, mirrored
  double cop_m[2]{};              ///< commanded CoP, mirrored (after the clamp)
  bool cop_clamped = false;
  bool step_x_at_bound = false, step_y_at_bound = false, time_at_bound = false;
  bool stop_hold = false;         ///< stopping: the double support held, the DCM brought to rest
  double landing_height_m = 0.0;  ///< the swing descent's end over the stance foot
};

/// The DCM planner. One per gait; not shared between threads.
class DcmPlanner final : public gait::StepPlanner {
 public:
  explicit DcmPlanner(const DcmConfig& config = DcmConfig{}) noexcept { (void)configure(config); }

  /// Validates and takes a configuration (kInvalidArgument: kept unready, plan()
  /// then gives the safe command and kNotReady). Resets the per-step state.
  [[nodiscard]] Status configure(const DcmConfig& config) noexcept;

  [[nodiscard]] Status plan(const gait::StepPlanInputs& in,
                            policy::CoordinatorOutputs& out) noexcept override;
  void on_phase_change(policy::Phase new_phase, policy::Side new_stance) noexcept override;

  [[nodiscard]] bool ready() const noexcept { return ready_; }
  [[nodiscard]] const DcmConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const DcmDiagnostics& diagnostics() const noexcept { return diag_; }
  [[nodiscard]] double omega_1ps() const noexcept { return omega_; }
  /// Nominal DCM offset b_nom (mirrored) for a forward speed: b_x = L/(E - 1),
  /// b_y = -W/(E + 1) with E = exp(omega (T_nom + T_ds)), L = gain v (T_nom + T_ds).
  void nominal(double v_des_mps, double* u_nom_m, double* b_nom_m) const noexcept;

 private:
  Status plan_single(const gait::StepPlanInputs& in, double v_nom, double s,
                     policy::CoordinatorOutputs& out) noexcept;
  Status plan_double(const gait::StepPlanInputs& in, double v_nom, double s,
                     policy::CoordinatorOutputs& out) noexcept;
  void note_phase(policy::Phase phase, policy::Side stance) noexcept;
  /// The CoP's rate bound (cop_rate_max_mps) from this phase's last command; returns
  /// whether it moved r.
  bool limit_cop_rate(double* r) noexcept;

  DcmConfig cfg_{};
  double omega_ = 0.0;
  bool ready_ = false;
  DcmDiagnostics diag_{};
  double v_nom_mps_ = 0.0;   // the nominal speed, v_des rate-limited
  double v_corr_mps_ = 0.0;  // the integral speed correction
  // Per-step state: the phase last seen, the swing foot last seen in single
  // support (world-side, relative to the stance foot) and the other foot in double
  // support (world-side, relative to the next stance foot).
  bool seen_ = false;
  policy::Phase last_phase_ = policy::Phase::kDoubleSupport;
  policy::Side last_stance_ = policy::Side::kLeft;
  bool have_swing_ = false;
  double last_swing_m_[3]{};
  double last_swing_vz_mps_ = 0.0;
  double landing_height_m_ = 0.0;  // the descent's end over the stance foot (learned at touchdowns)
  bool have_other_ = false;
  double other_foot_m_[2]{};
  bool have_cop_ = false;  // cop_m_ holds this phase's last commanded CoP (mirrored)
  double cop_m_[2]{};
};

}  // namespace stride::core::dcm
