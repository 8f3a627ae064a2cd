// Configuration file loader: the strict JSON reader (drivers/json_reader.h) over
// declaration tables, one per section (unknown keys are refused: a typo in a gain
// name must not silently fall back to a default).
#include "stride/firmware/config.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/json_position.h"
#include "stride/drivers/json_reader.h"
#include "stride/drivers/protocol.h"

namespace stride::firmware {

using nlohmann::json;
namespace sv = stride::core::supervisor;

std::string ConfigError::message() const {
  std::ostringstream s;
  s << file;
  if (line > 0) s << ':' << line << ':' << column;
  s << ": ";
  if (!path.empty()) s << path << ": ";
  s << reason;
  return s.str();
}

void line_column(const std::string& text, std::size_t byte_offset, int& line, int& column) {
  stride::json_position::line_column(text, byte_offset, line, column);
}

const char* walk_planner_name(WalkPlanner p) noexcept { return p == WalkPlanner::kDcm ? "dcm" : "ics"; }

namespace {

namespace jr = stride::jsonr;
using jr::fail;
using jr::Object;
using jr::Params;
namespace gait = stride::core::gait;
namespace dcm = stride::core::dcm;
namespace est = stride::core::estimation;
namespace ll = stride::core::lowlevel;
namespace pol = stride::core::policy;

// Keys any object of the file may carry as commentary.
const jr::CommentKeys kComments = {"_comment*", "$comment"};

// ---- the declaration tables: every scalar key of the file once ----------------
// (key, type, range, unit, meaning); the default is the struct's initial value
// (FirmwareConfig and the core's config structs) unless a table says otherwise.

using FC = FirmwareConfig;

const Params<FC>& top_params() {
  static const Params<FC> t = {
      jr::scaled<FC>(
          "format_version", [](const FC&) { return 1.0; }, [](FC&, double) {}, 1, 1, true, "",
          "the file format's version")
          .required(),
      jr::scaled<FC>(
          "period_ms", [](const FC& c) { return static_cast<double>(c.period_ns) / 1e6; },
          [](FC& c, double ms) { c.period_ns = static_cast<std::int64_t>(std::llround(ms * 1e6)); }, 0.25,
          20.0, false, "ms", "control period (2.5 = 400 Hz)")
          .required(),
      jr::number<FC>(
          "v_des_mps", [](FC & c) -> auto& { return c.v_des_mps; }, -0.5, 1.5, "m/s",
          "default walking speed; within [v_des_min_mps, v_des_max_mps]")
          .required(),
      jr::number<FC>(
          "v_des_min_mps", [](FC & c) -> auto& { return c.v_des_min_mps; }, -0.5, 1.5, "m/s",
          "operator set-points are clamped to [v_des_min_mps, v_des_max_mps]"),
      jr::number<FC>(
          "v_des_max_mps", [](FC & c) -> auto& { return c.v_des_max_mps; }, -0.5, 1.5, "m/s", ""),
      jr::text<FC>(
          "control_socket", [](FC & c) -> auto& { return c.control_socket; },
          "Unix datagram socket path (`@name` = abstract namespace)"),
      jr::boolean<FC>(
          "auto_stand", [](FC & c) -> auto& { return c.auto_stand; },
          "enable torque and stand as soon as preflight passes (false: wait for `stand`)"),
  };
  return t;
}

const Params<WalkConfig>& walk_params() {
  using W = WalkConfig;
  static const Params<W> t = {
      jr::number<W>(
          "min_double_support_s", [](W & k) -> auto& { return k.min_double_support_s; }, 0.0, 1.0, "s",
          "no lift-off sooner after touchdown"),
      jr::number<W>(
          "min_swing_s", [](W & k) -> auto& { return k.min_swing_s; }, 0.0, 1.0, "s",
          "no touchdown sooner after lift-off; below `max_swing_s`"),
      jr::number<W>(
          "min_planned_swing_s", [](W & k) -> auto& { return k.min_planned_swing_s; }, 0.0, 1.0, "s",
          "no lift-off while the single-support search of that cycle plans a shorter swing"),
      jr::boolean<W>(
          "abort_unclear_swing", [](W & k) -> auto& { return k.abort_unclear_swing; },
          "a lifted foot that never cleared `min_clearance_m`, still loaded, with its touchdown planned "
          "sooner than `min_planned_swing_s`: back to double support"),
      jr::number<W>(
          "latch_touchdown_x_s", [](W & k) -> auto& { return k.latch_touchdown_x_s; }, 0.0, 0.2, "s",
          "x_td held over the last this long of a swing (the foot's x on the analytic terminal controller)"),
      jr::number<W>(
          "liftoff_knee_rad", [](W & k) -> auto& { return k.liftoff_knee_rad; }, 0.0, 1.5, "rad",
          "double support: the trailing foot lifts off once its knee is straighter than this, whatever "
          "t_t* says; 0 = off"),
      jr::number<W>(
          "max_step_ahead_of_com_m", [](W & k) -> auto& { return k.max_step_ahead_of_com_m; }, 0.0, 2.0, "m",
          "the coordinator searches x_td only up to this far ahead of the CoM's predicted place at "
          "touchdown; 0 = off"),
      jr::number<W>(
          "max_swing_speed_mps", [](W & k) -> auto& { return k.max_swing_speed_mps; }, 0.0, 20.0, "m/s",
          "the coordinator searches x_td only up to the swing foot's x plus this mean speed times the "
          "time to touchdown; 0 = off"),
      jr::boolean<W>(
          "attitude_priority", [](W & k) -> auto& { return k.attitude_priority; },
          "the low level's attitude priority, at every speed"),
      jr::number<W>(
          "min_clearance_m", [](W & k) -> auto& { return k.min_clearance_m; }, 0.0, 0.2, "m",
          "the swing foot must have risen this high before a touchdown counts"),
      jr::number<W>(
          "max_swing_s", [](W & k) -> auto& { return k.max_swing_s; }, 0.1, 10.0, "s",
          "a longer swing is a controller fault"),
      jr::number<W>(
          "max_double_support_s", [](W & k) -> auto& { return k.max_double_support_s; }, 0.1, 10.0, "s",
          "a longer double support while walking is a controller fault"),
      jr::number<W>(
          "seek_ground_mps2", [](W & k) -> auto& { return k.seek_ground_mps2; }, 0.0, 50.0, "m/s^2",
          "downward swing acceleration once touchdown is overdue without contact (at or below the stance "
          "foot's height it replaces the plan's)"),
      jr::number<W>(
          "stop_speed_mps", [](W & k) -> auto& { return k.stop_speed_mps; }, 0.0, 1.0, "m/s",
          "|CoM velocity| under which a stopping robot counts as stopped"),
      jr::number<W>(
          "v_des_ramp_mps2", [](W & k) -> auto& { return k.v_des_ramp_mps2; }, 0.0, 100.0, "m/s^2",
          "ramp of the commanded speed; 0 = switch the sagittal table at once"),
      jr::number<W>(
          "swing_lag_s", [](W & k) -> auto& { return k.swing_lag_s; }, 0.0, 0.04, "s",
          "the drives' lag: the swing foot's state the planner sees is predicted this far ahead with the "
          "swing accelerations commanded over it (whole cycles); 0 = off"),
      jr::choice<W>(
          "planner", [](W & k) -> auto& { return k.planner; },
          {{"ics", WalkPlanner::kIcs}, {"dcm", WalkPlanner::kDcm}},
          "the step planner behind the gait's seam: the ICS coordinator on the walking tables, or the DCM "
          "planner (core/dcm)"),
  };
  return t;
}

const Params<dcm::DcmConfig>& dcm_params() {
  using D = dcm::DcmConfig;
#define STRIDE_DCM(key, lo, hi, unit, doc) \
  jr::number<D>(                           \
      #key, [](D & d) -> auto& { return d.key; }, lo, hi, unit, doc)
  static const Params<D> t = {
      STRIDE_DCM(gravity_mps2, 1.0, 20.0, "m/s^2", "g (default tables/constants.h)"),
      STRIDE_DCM(lipm_height_m, 0.3, 2.0, "m", "LIPM height h (default tables/constants.h)"),
      STRIDE_DCM(mass_kg, 1.0, 500.0, "kg", "mass (default tables/constants.h)"),
      STRIDE_DCM(step_time_nominal_s, 0.05, 2.0, "s", "nominal single support; min <= nominal <= max"),
      STRIDE_DCM(step_time_min_s, 0.05, 2.0, "s", "shortest single support the QP may choose"),
      STRIDE_DCM(step_time_max_s, 0.05, 2.0, "s", "longest single support"),
      STRIDE_DCM(double_support_s, 0.0, 2.0, "s", "nominal double support; min <= nominal <= max"),
      STRIDE_DCM(double_support_min_s, 0.0, 2.0, "s", "no lift-off sooner"),
      STRIDE_DCM(double_support_max_s, 0.0, 2.0, "s", "longest double support"),
      STRIDE_DCM(double_support_dcm_tolerance_m, 0.0, 1.0, "m",
                 "double support extended while the DCM is farther than this from its reference"),
      STRIDE_DCM(step_width_nominal_m, 0.0, 1.0, "m", "nominal step width (mirrored y of the next foot)"),
      STRIDE_DCM(nominal_speed_gain, 0.1, 10.0, "",
                 "the nominal step is this times v_des times the step period"),
      STRIDE_DCM(nominal_speed_rate_mps2, 0.0, 100.0, "m/s^2",
                 "the nominal speed follows v_des at most this fast, from 0; 0 = at once"),
      STRIDE_DCM(speed_integral_gain_1ps, 0.0, 100.0, "1/s",
                 "integral correction of the speed error; 0 = off"),
      STRIDE_DCM(speed_correction_max_mps, 0.0, 2.0, "m/s", "bound on the integral speed correction"),
      STRIDE_DCM(step_length_min_m, -1.5, 1.5, "m", "box on the step's x"),
      STRIDE_DCM(step_length_max_m, -1.5, 1.5, "m", "not less than `step_length_min_m`"),
      STRIDE_DCM(step_width_min_m, -0.5, 1.0, "m", "box on the step's mirrored y (toward the swing side)"),
      STRIDE_DCM(step_width_max_m, -0.5, 1.0, "m", "not less than `step_width_min_m`"),
      STRIDE_DCM(weight_step_x, 1e-9, 1e9, "", "QP weight"),
      STRIDE_DCM(weight_step_y, 1e-9, 1e9, "", "QP weight"),
      STRIDE_DCM(weight_tau, 1e-9, 1e9, "", "QP weight"),
      STRIDE_DCM(weight_offset_x, 1e-9, 1e9, "", "QP weight"),
      STRIDE_DCM(weight_offset_y, 1e-9, 1e9, "", "QP weight"),
      STRIDE_DCM(dcm_gain_1ps, 0.0, 100.0, "1/s", "DCM feedback gain"),
      STRIDE_DCM(cop_half_length_m, 0.0, 0.5, "m", "CoP limit, x"),
      STRIDE_DCM(cop_half_width_m, 0.0, 0.5, "m", "CoP limit, y"),
      STRIDE_DCM(cop_rate_max_mps, 0.0, 100.0, "m/s",
                 "within a phase the commanded CoP moves at most this fast per axis; 0 = off"),
      STRIDE_DCM(swing_height_m, 0.001, 0.5, "m", "swing apex clearance"),
      STRIDE_DCM(swing_apex_fraction, 0.05, 0.95, "", "apex at this fraction of the chosen step time"),
      STRIDE_DCM(swing_min_horizon_s, 0.001, 0.5, "s", "shortest horizon the swing cubics divide by"),
      STRIDE_DCM(swing_max_accel_mps2, 0.1, 1000.0, "m/s^2", "per-axis bound on the swing acceleration"),
      STRIDE_DCM(swing_terminal_s, 0.0, 0.5, "s", "terminal swing below this time to touchdown"),
      STRIDE_DCM(swing_landing_height_max_m, 0.0, 0.1, "m",
                 "the descent ends where the last swing met the ground (over the stance foot), within "
                 "+- this; 0 = at the stance foot's height"),
      STRIDE_DCM(swing_landing_speed_mps, 0.0, 2.0, "m/s",
                 "the descent meets the ground at the chosen step time moving down this fast; 0 = at rest"),
      STRIDE_DCM(transition_threshold_s, 0.0, 0.1, "s", "transition due at or below this time"),
      STRIDE_DCM(control_period_s, 0.0001, 0.1, "s", "the control period"),
      jr::integer<D>(
          "qp_max_iterations", [](D & d) -> auto& { return d.qp_max_iterations; }, 1, 1000, "",
          "active-set iterations of the QP"),
  };
#undef STRIDE_DCM
  return t;
}

const Params<EstimatorConfig>& estimator_params() {
  using E = EstimatorConfig;
#define STRIDE_EST(key, lo, hi, unit, doc) \
  jr::number<E>(                           \
      #key, [](E & e) -> auto& { return e.key; }, lo, hi, unit, doc)
#define STRIDE_ESTB(key, doc) \
  jr::boolean<E>(             \
      #key, [](E & e) -> auto& { return e.key; }, doc)
  static const Params<E> t = {
      STRIDE_EST(contact_on_N, 1.0, 2000.0, "N", "contact when fz rises above this"),
      STRIDE_EST(contact_off_N, 0.0, 2000.0, "N",
                 "no contact when fz falls below this; below `contact_on_N`"),
      STRIDE_ESTB(debounce_contact,
                  "touchdown once the integral of (fz - contact_on_N) reaches `contact_on_impulse_Ns`, "
                  "lift-off once fz < contact_off_N for `contact_off_hold_s`"),
      STRIDE_EST(contact_on_impulse_Ns, 0.0, 100.0, "N s", ""),
      STRIDE_EST(contact_off_hold_s, 0.0, 0.5, "s", ""),
      STRIDE_ESTB(filter_joint_vel, "per-joint Kalman filter on angle and velocity"),
      STRIDE_EST(joint_pos_sigma_rad, 1e-9, 0.1, "rad", "reported angle noise, 1 sigma"),
      STRIDE_EST(joint_vel_sigma_radps, 1e-6, 10.0, "rad/s", "reported velocity noise, 1 sigma"),
      STRIDE_EST(joint_acc_sigma_radps2, 1e-3, 1e4, "rad/s^2", "process: white joint acceleration, 1 sigma"),
      STRIDE_ESTB(fuse_imu, "IMU/leg-kinematics Kalman filter"),
      STRIDE_EST(acc_sigma_mps2, 1e-4, 100.0, "m/s^2", "process: accelerometer noise and bias, 1 sigma"),
      STRIDE_EST(foot_pos_sigma_m, 1e-6, 1.0, "m", "a contact foot's kinematic torso position, 1 sigma"),
      STRIDE_EST(foot_vel_sigma_mps, 1e-6, 10.0, "m/s", "a contact foot's kinematic torso velocity, 1 sigma"),
      STRIDE_EST(contact_full_N, 0.0, 5000.0, "N",
                 "the force weight ramps 0..1 over contact_off_N..this; above `contact_off_N`"),
      STRIDE_EST(slip_vel_mps, 1e-3, 10.0, "m/s",
                 "a foot whose velocity innovation exceeds this is down-weighted"),
      jr::vector<E>(
          "p_T_imu_m", [](E & e) -> auto& { return e.p_T_imu_m; }, -1.0, 1.0, "m",
          "IMU position on the torso, torso frame"),
      STRIDE_ESTB(estimate_tilt_bias, "AHRS tilt bias averaged while still"),
      STRIDE_EST(still_rate_radps, 1e-4, 10.0, "rad/s", "still: |omega| below this"),
      STRIDE_EST(still_acc_tol_mps2, 1e-3, 10.0, "m/s^2", "still: | |f| - g | below this"),
      STRIDE_EST(still_min_s, 0.0, 60.0, "s", "still this long before the bias is averaged"),
      STRIDE_EST(tilt_bias_tau_s, 0.01, 600.0, "s", "time constant of the bias average"),
      STRIDE_EST(tilt_bias_max_rad, 0.0, 0.5, "rad", "bound of the estimated bias"),
      STRIDE_EST(fz_filter_tau_s, 0.0, 1.0, "s",
                 "time constant of the filtered foot normal force (the low level's `cop_sensed_load`)"),
  };
#undef STRIDE_EST
#undef STRIDE_ESTB
  return t;
}

const Params<LowLevelConfig>& lowlevel_params() {
  using L = LowLevelConfig;
#define STRIDE_LL(key, lo, hi, unit, doc) \
  jr::number<L>(                          \
      #key, [](L & l) -> auto& { return l.key; }, lo, hi, unit, doc)
#define STRIDE_LLW(key, lo, hi, unit, doc) \
  jr::number<L>(                           \
      "weights_" #key, [](L & l) -> auto& { return l.weights.key; }, lo, hi, unit, doc)
#define STRIDE_LLD(key, lo, hi, unit, doc) \
  jr::number<L>(                           \
      #key, [](L & l) -> auto& { return l.distribution.key; }, lo, hi, unit, doc)
  static const Params<L> t = {
      jr::boolean<L>(
          "swing_ankle_hold", [](L & l) -> auto& { return l.swing_ankle_hold; },
          "real ankles: a foot off contact has its roll and pitch drives PD-held to keep the sole level "
          "in Ground (off: those drives get 0 off contact)"),
      STRIDE_LL(swing_ankle_kp_Nm_per_rad, 0.0, 1.0e4, "N m/rad", "held swing ankle's stiffness"),
      STRIDE_LL(swing_ankle_kd_Nms_per_rad, 0.0, 1.0e3, "N m s/rad", "held swing ankle's damping"),
      STRIDE_LL(swing_ankle_tau_max_Nm, 0.0, stride::core::model::kFootTorqueLimit_Nm, "N m",
                "|tau| of a held swing ankle"),
      jr::boolean<L>(
          "cop_sensed_load", [](L & l) -> auto& { return l.cop_sensed_load; },
          "rigid soles: a contact foot's ankle torques also within the CoP limits of its sensed load "
          "(the estimator's filtered fz, times `cop_sensed_load_frac`); off: of the planned load only"),
      jr::boolean<L>(
          "ankle_joint_axes", [](L & l) -> auto& { return l.ankle_joint_axes; },
          "real ankles: a contact foot's roll and pitch drive torques are the planned ground moment "
          "projected on the ankle's joint axes at the reported angles (off: its Ground x and y, a point "
          "foot)"),
      jr::boolean<L>(
          "ankle_drive_bound", [](L & l) -> auto& { return l.ankle_drive_bound; },
          "a contact foot's roll and pitch drive torques (on the joint axes with `ankle_joint_axes`) within "
          "`foot_roll_tau_max_Nm` / `foot_pitch_tau_max_Nm`: rows of the force distribution, the stance "
          "torques scaled into them, the output clamped at them (off: only the 150 N m foot clamp)"),
      STRIDE_LL(foot_roll_tau_max_Nm, 1.0, stride::core::model::kFootTorqueLimit_Nm, "N m",
                "the foot roll drive's rating `ankle_drive_bound` uses (the shipped joints' foot_roll)"),
      STRIDE_LL(foot_pitch_tau_max_Nm, 1.0, stride::core::model::kFootTorqueLimit_Nm, "N m",
                "the foot pitch drive's rating `ankle_drive_bound` uses (the shipped joints' foot_pitch)"),
      STRIDE_LL(cop_sensed_load_frac, 0.0, 2.0, "", "the fraction of the sensed load `cop_sensed_load` uses"),
      STRIDE_LLD(cop_corner_sum, 1.0, 2.0, "",
                 "the sole's corners cut from the CoP limits: |tau_x|/w + |tau_y|/l <= this fz (2: none)"),
      STRIDE_LLD(
          cop_margin, 0.05, 1.0, "",
          "the fraction of the sole's CoP limits the force distribution and the stance-foot clamp use"),
      STRIDE_LL(height_m, 0.3, 2.0, "m", "CoM height above the stance foot"),
      STRIDE_LL(kp_height_1ps2, 0.0, 1e4, "1/s^2", "CoM height PD"),
      STRIDE_LL(kd_height_1ps, 0.0, 1e3, "1/s", "CoM height PD"),
      STRIDE_LL(kp_torso_Nmprad, 0.0, 1e5, "N m/rad", "desired moment per rad of torso attitude error"),
      STRIDE_LL(kd_torso_Nmsprad, 0.0, 1e4, "N m s/rad", "desired moment per rad/s of torso rate error"),
      STRIDE_LL(yaw_moment_limit_Nm, 0.0, 1e3, "N m", "clamp of the yaw part of the attitude PD's moment"),
      STRIDE_LL(kp_torso_accel_1ps2, 0.0, 1e4, "1/s^2", "torso angular-acceleration target of the DBFC row"),
      STRIDE_LL(kd_torso_accel_1ps, 0.0, 1e3, "1/s", "torso angular-acceleration target of the DBFC row"),
      STRIDE_LL(ki_swing_1ps, 0.0, 1e3, "1/s", "swing integrator gain (eq. 41)"),
      STRIDE_LL(swing_int_limit_mps2, 0.0, 1e3, "m/s^2", "clamp of the swing integrator state"),
      jr::boolean<L>(
          "hold_unlifted_feet", [](L & l) -> auto& { return l.hold_unlifted_feet; },
          "a foot becomes a swing foot only when the high level lifts it (false: the estimator's contact "
          "alone decides)"),
      STRIDE_LL(held_limit_scale, 0.0, 1.0, "",
                "friction and CoP limits of a held foot, as a fraction of the normal ones"),
      STRIDE_LL(
          attitude_priority, 0.0, 1.0, "",
          "single support, stance wrench on the CoP limits: 0 = keep the demanded force, 1 = attitude first"),
      STRIDE_LLW(base, 0.0, 1e12, "", "DBFC weight: unactuated base rows"),
      STRIDE_LLW(stance, 0.0, 1e12, "", "DBFC weight: stance foot acceleration"),
      STRIDE_LLW(swing, 0.0, 1e12, "", "DBFC weight: swing foot acceleration"),
      STRIDE_LLW(torso, 0.0, 1e12, "", "DBFC weight: torso angular acceleration"),
      STRIDE_LLW(eps_udot, 0.0, 1e12, "", "DBFC weight: joint accelerations"),
      STRIDE_LLW(eps_tau, 0.0, 1e12, "", "DBFC weight: joint torques"),
      STRIDE_LLW(d_null_1ps, 0.0, 1e4, "1/s", "joint damping the udot regulariser pulls toward"),
      STRIDE_LLW(yaw_posture, 0.0, 1e12, "", "DBFC weight: hip-yaw posture row"),
      STRIDE_LLW(kp_yaw_posture_1ps2, 0.0, 1e4, "1/s^2", "hip-yaw posture row"),
      STRIDE_LLW(kd_yaw_posture_1ps, 0.0, 1e3, "1/s", "hip-yaw posture row"),
      STRIDE_LLW(eps_tau_z, 0.0, 1e12, "", "regulariser of the stance feet's ground yaw torques"),
      STRIDE_LLD(mu, 0.0, 5.0, "", "Coulomb friction of the force distribution"),
      STRIDE_LLD(foot_half_width_m, 0.0, 0.5, "m", "sole half width w_f"),
      STRIDE_LLD(foot_half_length_m, 0.0, 0.5, "m", "sole half length l_f"),
      STRIDE_LLD(fz_min_N, 0.0, 2000.0, "N", "least normal force per foot"),
      STRIDE_LLD(a_torque_1pm2, 0.0, 1e6, "1/m^2", "weight on the foot torques (eq. 39)"),
      STRIDE_LLD(eps_split_1pN, 0.0, 1e3, "1/N", "regularisation of the vertical split"),
      STRIDE_LLD(k_eq_force_1pN, 0.0, 1e12, "1/N", "equality penalty on the force rows"),
      STRIDE_LLD(k_eq_moment_1pNm2, 0.0, 1e12, "1/(N m^2)", "equality penalty on the moment rows"),
      STRIDE_LLD(infeasible_tol_N, 0.0, 1e3, "N",
                 "equality residual above which the distribution is infeasible"),
  };
#undef STRIDE_LL
#undef STRIDE_LLW
#undef STRIDE_LLD
  return t;
}

using CC = pol::CoordinatorConfig;

const Params<CC>& coordinator_params() {
#define STRIDE_CO(key, field, lo, hi, unit, doc) \
  jr::number<CC>(                                \
      key, [](CC & c) -> auto& { return c.field; }, lo, hi, unit, doc)
#define STRIDE_COI(key, field, lo, hi, doc) \
  jr::integer<CC>(                          \
      key, [](CC & c) -> auto& { return c.field; }, lo, hi, "", doc)
#define STRIDE_COB(key, field, doc) \
  jr::boolean<CC>(                  \
      key, [](CC & c) -> auto& { return c.field; }, doc)
  static const Params<CC> t = {
      STRIDE_CO("mass_kg", mass_kg, 1.0, 500.0, "kg", "model mass (default tables/constants.h)"),
      STRIDE_CO("lipm_height_m", lipm_height_m, 0.3, 2.0, "m", "LIPM height (default tables/constants.h)"),
      STRIDE_CO("omega_sq_1ps2", omega_sq_1ps2, 0.1, 1000.0, "1/s^2", "g / h (default tables/constants.h)"),
      STRIDE_CO("transition_threshold_s", transition_threshold_s, 0.0, 0.1, "s",
                "transition due when the chosen t_td / t_t is at or below this"),
      jr::choice<CC>(
          "search", [](CC & c) -> auto& { return c.search; },
          {{"table_scan", CC::Search::kTableScan}, {"fits", CC::Search::kFits}},
          "single-support search: the exact scan of the summed full tables, or the paper's fits"),
      jr::choice<CC>(
          "refine_mode", [](CC & c) -> auto& { return c.refine.mode; },
          {{"parabolic", CC::Refinement::Mode::kParabolic}, {"subsample", CC::Refinement::Mode::kSubsample}},
          "refinement of the sampled minimum in t"),
      STRIDE_CO("refine_accept", refine.accept, 0.0, 1e3, "value",
                "a refined t is kept only this much above the best sample"),
      STRIDE_COI("refine_subdivisions", refine.subdivisions, 1, 1000,
                 "subsample refinement: sub-samples on each side"),
      STRIDE_CO("terminal_start_s", terminal_swing.start_s, 0.0, 1.0, "s",
                "below this time to touchdown the swing axes use the analytic controller"),
      jr::vector<CC>(
          "terminal_effort_weight", [](CC & c) -> auto& { return c.terminal_swing.effort_weight; }, 0.0, 1e6,
          "value/(m/s^2)^2 s", "analytic swing: effort weights (x y z), the swing tables' w_acc"),
      jr::vector<CC>(
          "terminal_touchdown_velocity_weight",
          [](CC & c) -> auto& { return c.terminal_swing.touchdown_velocity_weight; }, -1.0, 1e9,
          "value/(m/s)^2", "analytic swing: touchdown-velocity cost (x y z); < 0: a hard constraint"),
      jr::vector<CC>(
          "terminal_touchdown_velocity_mps",
          [](CC & c) -> auto& { return c.terminal_swing.touchdown_velocity_mps; }, -10.0, 10.0, "m/s",
          "analytic swing: foot velocity aimed for at touchdown (x y z)"),
      STRIDE_COB("terminal_free_touchdown_velocity_x", terminal_swing.free_touchdown_velocity[0],
                 "analytic swing, x: touchdown velocity left free"),
      STRIDE_COB("terminal_free_touchdown_velocity_y", terminal_swing.free_touchdown_velocity[1],
                 "analytic swing, y: touchdown velocity left free"),
      STRIDE_COB("terminal_free_touchdown_velocity_z", terminal_swing.free_touchdown_velocity[2],
                 "analytic swing, z: touchdown velocity left free"),
      STRIDE_CO("terminal_value_cap", terminal_swing.value_cap, -1e9, 1e9, "value",
                "cap of the analytic value (the swing tables' fall value); <= 0: none"),
      STRIDE_CO("terminal_min_horizon_s", terminal_swing.min_horizon_s, 1e-6, 1.0, "s",
                "shortest horizon the analytic controller divides by"),
      STRIDE_CO("scan_terminal_step_s", scan.terminal_step_s, -1.0, 1.0, "s",
                "table scan: extra t_td samples in the terminal region at this spacing; <= 0: only the table "
                "nodes"),
      STRIDE_COB("scan_refine", scan.refine, "table scan: refine t_td* between table layers"),
      STRIDE_COB("scan_prefetch", scan.prefetch,
                 "table scan: prefetch the rows it will read (results identical)"),
      STRIDE_CO("scan_reach_penalty", scan.reach_penalty, 0.0, 1e9, "value",
                "table scan: added to a touchdown place beyond the reach bound"),
      STRIDE_COI("fits_num_td_samples", fits.num_td_samples, 0, 10000,
                 "fits: t_td samples of the coarse search; 0 = the stance fit's grid"),
      STRIDE_COI("fits_polish_iterations", fits.polish_iterations, 0, 1000,
                 "fits: pattern-search iterations on the full tables; 0 = off"),
      STRIDE_COB("fits_node_scan", fits.node_scan,
                 "fits: evaluate every x_td and y_td node before the polish"),
      STRIDE_CO("fits_polish_initial_step", fits.polish_initial_step, 0.0, 1000.0, "grid steps",
                "fits: first pattern-search step"),
      STRIDE_COI("fits_num_candidates", fits.num_candidates, 1, 100,
                 "fits: local minima re-ranked on the full tables; 1 = off"),
      STRIDE_COI("fits_candidate_polish_iterations", fits.candidate_polish_iterations, 0, 1000,
                 "fits: polish iterations per candidate"),
      STRIDE_COI("fits_true_scan_stride", fits.true_scan_stride, 0, 10000,
                 "fits: full tables at every n-th t_td sample when re-ranking; 0 = off"),
      STRIDE_COI("double_support_num_samples", double_support.num_samples, 0, 10000,
                 "double support: t_t samples; 0 = 4 per grid step"),
  };
#undef STRIDE_CO
#undef STRIDE_COI
#undef STRIDE_COB
  return t;
}

const Params<StandingConfig>& standing_params() {
  using S = StandingConfig;
  static const Params<S> t = {
      jr::number<S>(
          "mass_kg", [](S & s) -> auto& { return s.mass_kg; }, 1.0, 500.0, "kg",
          "model mass (default tables/constants.h)"),
      jr::number<S>(
          "lipm_height_m", [](S & s) -> auto& { return s.lipm_height_m; }, 0.3, 2.0, "m",
          "LIPM height (default tables/constants.h)"),
      jr::number<S>(
          "omega_sq_1ps2", [](S & s) -> auto& { return s.omega_sq_1ps2; }, 0.1, 1000.0, "1/s^2",
          "g / h (default tables/constants.h)"),
  };
  return t;
}

const Params<FC>& rt_params() {
  static const Params<FC> t = {
      jr::integer<FC>(
          "priority", [](FC & c) -> auto& { return c.rt.priority; }, 1, 99, "", "SCHED_FIFO priority")
          .required(),
      jr::integer<FC>(
          "cpu", [](FC & c) -> auto& { return c.rt.cpu; }, -1, 1023, "",
          "CPU to pin the RT thread to; -1 = no affinity"),
      jr::boolean<FC>(
          "lock_memory", [](FC & c) -> auto& { return c.rt.lock_memory; },
          "mlockall(MCL_CURRENT | MCL_FUTURE)"),
      jr::scaled<FC>(
          "stack_prefault_kib", [](const FC& c) { return c.rt.stack_prefault_bytes / 1024.0; },
          [](FC& c, double k) { c.rt.stack_prefault_bytes = static_cast<std::uint32_t>(k * 1024); }, 0, 65536,
          true, "KiB", "stack prefaulted before the loop"),
      jr::boolean<FC>(
          "require_rt", [](FC & c) -> auto& { return c.rt.require_rt; },
          "true: refuse to run when RT setup fails; false: a warning, the firmware runs degraded"),
      jr::integer<FC>(
          "warm_lead_us", [](FC & c) -> auto& { return c.rt.warm_lead_us; }, 0, 2000, "us",
          "the loop wakes this long before each period and the active controller warms its caches "
          "(`ModeController::warm`), then it spins to the period; under half the period; 0 = off"),
  };
  return t;
}

const Params<FC>& log_params() {
  static const Params<FC> t = {
      jr::text<FC>(
          "path", [](FC & c) -> auto& { return c.log_path; }, "log file")
          .required(),
      jr::integer<FC>(
          "ring_records", [](FC & c) -> auto& { return c.log_ring_records; }, 64, 1 << 20, "",
          "log ring size (a power of two)"),
  };
  return t;
}

const Params<FC>& supervisor_params() {
#define STRIDE_SV(key, lo, hi, unit, doc) \
  jr::number<FC>(                         \
      #key, [](FC & c) -> auto& { return c.limits.key; }, lo, hi, unit, doc)
  static const Params<FC> t = {
      jr::scaled<FC>(
          "node_deadline_ms",
          [](const FC& c) { return static_cast<double>(c.limits.node_deadline_ns[0]) / 1e6; },
          [](FC& c, double ms) {
            for (auto& d : c.limits.node_deadline_ns) d = static_cast<std::int64_t>(ms * 1e6);
          },
          0.1, 1000.0, false, "ms",
          "default data deadline of every node (`hold_cycles` and `nodes[].deadline_ms` override it)")
          .required(),
      jr::integer<FC>(
          "max_consecutive_overruns", [](FC & c) -> auto& { return c.limits.max_consecutive_overruns; }, 1,
          1000, "", "this many overruns in a row trip")
          .required(),
      STRIDE_SV(tau_cmd_trip_factor, 1.0, 10.0, "", "a command beyond this times the joint's tau_max trips"),
      STRIDE_SV(tau_meas_trip_factor, 1.0, 10.0, "",
                "a measured torque beyond this times the joint's tau_max trips (a drive at its rating "
                "reports it plus its sensing noise)"),
      STRIDE_SV(gyro_max_radps, 0.1, 1000.0, "rad/s", "IMU rate range, per axis"),
      STRIDE_SV(acc_max_mps2, 1.0, 2000.0, "m/s^2", "IMU specific force range, per axis"),
      STRIDE_SV(quat_norm_tol, 1e-6, 0.5, "", "| |q| - 1 | above this is implausible"),
      STRIDE_SV(foot_force_min_N, -1e4, 0.0, "N", "below this the foot sensor is implausible"),
      STRIDE_SV(foot_force_max_N, 1.0, 1e5, "N", "above this the foot sensor is implausible"),
      STRIDE_SV(tilt_max_rad, 0.01, M_PI, "rad", "torso tilt from upright that means a fall"),
      jr::number<FC>(
          "safe_stop_ramp_s", [](FC & c) -> auto& { return c.safe_stop_ramp_s; }, 0.0, 10.0, "s",
          "torque ramp-down time in safe stop"),
      jr::number<FC>(
          "preflight_s", [](FC & c) -> auto& { return c.preflight_s; }, 0.0, 10.0, "s",
          "preflight must pass continuously this long"),
      jr::number<FC>(
          "preflight_timeout_s", [](FC & c) -> auto& { return c.preflight_timeout_s; }, 0.1, 600.0, "s",
          "preflight failing this long: stays refused, logs why"),
      jr::scaled<FC>(
          "heartbeat_timeout_ms",
          [](const FC& c) { return static_cast<double>(c.limits.heartbeat_timeout_ns) / 1e6; },
          [](FC& c, double ms) { c.limits.heartbeat_timeout_ns = static_cast<std::int64_t>(ms * 1e6); }, 1.0,
          10000.0, false, "ms", "preflight: every node's heartbeat younger than this", 250.0),
      STRIDE_SV(foot_force_step_max_N, 1.0, 1e5, "N",
                "a foot force stepping by more is rejected until confirmed"),
      STRIDE_SV(joint_jump_margin_rad, 0.0, 1.0, "rad",
                "added to qd_max_radps x dt before a joint sample is a jump"),
      STRIDE_SV(
          held_fraction_stop, 0.0, 1.0, "",
          "a node whose samples are held this fraction of the time (averaged) asks for a controlled stop "
          "into stand; 0 = off"),
      jr::integer<FC>(
          "drive_cmd_timeout_syncs", [](FC & c) -> auto& { return c.drive_cmd_timeout_syncs; }, 1, 40,
          "SYNCs",
          "a drive holds its last command this many SYNCs without a fresh one, then damps and sends EMCY"),
  };
#undef STRIDE_SV
  return t;
}

const Params<JointConfig>& joint_params() {
  using J = JointConfig;
  static const Params<J> t = {
      jr::number<J>(
          "offset_rad", [](J & j) -> auto& { return j.offset_rad; }, -M_PI, M_PI, "rad",
          "calibration: q = sign * (raw - offset)"),
      jr::number<J>(
          "sign", [](J & j) -> auto& { return j.sign; }, -1.0, 1.0, "",
          "+1 or -1; the command sent is sign * tau"),
      jr::number<J>(
          "q_min_rad", [](J & j) -> auto& { return j.limits.q_min_rad; }, -2 * M_PI, 2 * M_PI, "rad",
          "joint limit")
          .required(),
      jr::number<J>(
          "q_max_rad", [](J & j) -> auto& { return j.limits.q_max_rad; }, -2 * M_PI, 2 * M_PI, "rad",
          "joint limit, above `q_min_rad`")
          .required(),
      jr::number<J>(
          "qd_max_radps", [](J & j) -> auto& { return j.limits.qd_max_radps; }, 0.01, 1000.0, "rad/s",
          "|qd| above this is implausible")
          .required(),
      jr::number<J>(
          "tau_max_Nm", [](J & j) -> auto& { return j.limits.tau_max_Nm; }, 0.01, 1.0e4, "N m",
          "|measured torque| above this trips")
          .required(),
      jr::number<J>(
          "tau_cmd_max_Nm", [](J & j) -> auto& { return j.tau_cmd_max_Nm; }, 0.0, 1.0e4, "N m",
          "commands are clamped to this; at most `tau_max_Nm`")
          .default_is("`tau_max_Nm`"),
      jr::number<J>(
          "stand_kp_Nm_per_rad", [](J & j) -> auto& { return j.stand_kp_Nm_per_rad; }, 0.0, 1.0e5, "N m/rad",
          "posture-hold stiffness (the stand adapter)"),
      jr::number<J>(
          "stand_kd_Nms_per_rad", [](J & j) -> auto& { return j.stand_kd_Nms_per_rad; }, 0.0, 1.0e4,
          "N m s/rad", "posture-hold damping"),
      jr::number<J>(
          "safe_kd_Nms_per_rad", [](J & j) -> auto& { return j.safe_kd_Nms_per_rad; }, 0.0, 1.0e4,
          "N m s/rad", "damping in safe stop"),
  };
  return t;
}

// ---- the walk of the file ------------------------------------------------------

int joint_index(const std::string& name, const std::string& path) {
  for (int j = 0; j < kNumJoints; ++j)
    if (name == kJointNames[j]) return j;
  std::string all;
  for (const char* n : kJointNames) all += std::string(all.empty() ? "" : ", ") + n;
  fail(path, "unknown joint \"" + name + "\" (one of: " + all + ")");
}

void read_joint(Object o, JointConfig& jc, const std::string& name) {
  jc = JointConfig{};
  jr::read_params(o, joint_params(), jc);
  if (jc.sign != 1.0 && jc.sign != -1.0) fail(o.ptr("sign"), "must be +1 or -1");
  if (!(jc.limits.q_min_rad < jc.limits.q_max_rad))
    fail(o.ptr("q_max_rad"), "q_max_rad must be greater than q_min_rad for " + name);
  if (!o.has("tau_cmd_max_Nm")) jc.tau_cmd_max_Nm = jc.limits.tau_max_Nm;
  if (jc.tau_cmd_max_Nm > jc.limits.tau_max_Nm)
    fail(o.ptr("tau_cmd_max_Nm"), "value " + jr::number_text(jc.tau_cmd_max_Nm) + " out of range [0, " +
                                      jr::number_text(jc.limits.tau_max_Nm) + "] (at most tau_max_Nm)");
  o.done();
}

void read_dcm(Object o, dcm::DcmConfig& d) {
  jr::read_params(o, dcm_params(), d);
  o.done();
  if (!(d.step_time_min_s <= d.step_time_nominal_s && d.step_time_nominal_s <= d.step_time_max_s))
    fail("/walk/dcm/step_time_nominal_s", "must lie in [step_time_min_s, step_time_max_s]");
  if (!(d.double_support_min_s <= d.double_support_s && d.double_support_s <= d.double_support_max_s))
    fail("/walk/dcm/double_support_s", "must lie in [double_support_min_s, double_support_max_s]");
  if (!(d.step_length_min_m <= d.step_length_max_m))
    fail("/walk/dcm/step_length_max_m", "must not be less than step_length_min_m");
  if (!(d.step_width_min_m <= d.step_width_max_m))
    fail("/walk/dcm/step_width_max_m", "must not be less than step_width_min_m");
  dcm::DcmPlanner check;
  if (check.configure(d) != stride::core::Status::kOk) fail("/walk/dcm", "refused by the DCM planner");
}

void read_walk(Object w, WalkConfig& k) {
  jr::read_params(w, walk_params(), k);
  if (!(k.min_swing_s < k.max_swing_s)) fail("/walk/max_swing_s", "must be greater than min_swing_s");
  if (w.has("dcm")) read_dcm(w.child("dcm"), k.dcm);
  w.done();
}

void read_estimator(Object e, EstimatorConfig& k) {
  jr::read_params(e, estimator_params(), k);
  if (!(k.contact_off_N < k.contact_on_N)) fail("/estimator/contact_off_N", "must be less than contact_on_N");
  if (!(k.contact_full_N > k.contact_off_N))
    fail("/estimator/contact_full_N", "must be greater than contact_off_N");
  e.done();
}

void read_buses(Object& o, FirmwareConfig& c) {
  const json& b = o.at("buses");
  if (!b.is_array() || b.empty()) fail("/buses", "expected a non-empty array of buses");
  if (b.size() > static_cast<std::size_t>(kMaxBuses))
    fail("/buses", "at most " + std::to_string(kMaxBuses) + " buses");
  for (std::size_t i = 0; i < b.size(); ++i) {
    const std::string p = "/buses/" + std::to_string(i);
    Object bo(b[i], p, kComments);
    BusConfig bc;
    bc.name = bo.text("name");
    if (bc.name.empty() || bc.name.size() > 15)
      fail(p + "/name", "must be 1..15 characters (an interface name)");
    for (const auto& other : c.buses)
      if (other.name == bc.name) fail(p + "/name", "duplicate bus name \"" + bc.name + "\"");
    const std::string kind = bo.text("kind", "socketcan");
    if (kind == "socketcan")
      bc.kind = BusKind::kSocketCan;
    else if (kind == "virtual")
      bc.kind = BusKind::kVirtual;
    else if (kind == "inprocess")
      bc.kind = BusKind::kInProcess;
    else
      fail(p + "/kind", "unknown bus kind \"" + kind + "\" (socketcan, virtual, inprocess)");
    bc.bitrate_bps = static_cast<std::uint32_t>(bo.integer("bitrate_bps", 10'000, 8'000'000, 1'000'000));
    bc.fd = bo.boolean("fd", false);
    bo.done();
    c.buses.push_back(bc);
  }
}

// Per node kind (drive, imu, foot): the data deadline set by supervisor.hold_cycles (0: the
// default) and the controlled-stop bound set by supervisor.stop_hold_cycles (0: none).
struct HoldDeadlines {
  std::array<std::int64_t, 3> hold{}, stop{};
};

// Cycles counted as hold_cycles: a sample held h cycles is (h + 1) periods old, so the bound is
// (h + 1.5) periods.
std::array<std::int64_t, 3> read_kind_cycles(Object& s, const char* key, std::int64_t period_ns) {
  std::array<std::int64_t, 3> out{};
  if (!s.has(key)) return out;
  Object h = s.child(key);
  static constexpr const char* kKinds[3] = {"drive", "imu", "foot"};
  for (int k = 0; k < 3; ++k) {
    const auto cycles = h.integer(kKinds[k], 0, 400);
    out[k] = static_cast<std::int64_t>((static_cast<double>(cycles) + 1.5) * static_cast<double>(period_ns));
  }
  h.done();
  return out;
}

HoldDeadlines read_supervisor(Object s, FirmwareConfig& c) {
  HoldDeadlines d;
  jr::read_params(s, supervisor_params(), c);
  // The cycles a lost, late or rejected sample is held before the node is stale.
  d.hold = read_kind_cycles(s, "hold_cycles", c.period_ns);
  // The cycles up to which a node past its hold bound asks for a controlled stop into stand
  // instead of a safe stop.
  d.stop = read_kind_cycles(s, "stop_hold_cycles", c.period_ns);
  s.done();
  return d;
}

// The node's data deadline: the default, its kind's hold bound, or its own.
void set_deadline(FirmwareConfig& c, NodeConfig& nc, const HoldDeadlines& hold) {
  const std::size_t k = c.nodes.size();
  const int kind_slot = nc.kind == NodeKind::kJoint ? 0 : (nc.kind == NodeKind::kImu ? 1 : 2);
  if (hold.hold[kind_slot] > 0) c.limits.node_deadline_ns[k] = hold.hold[kind_slot];
  nc.deadline_ns = c.limits.node_deadline_ns[k];
  c.limits.node_stop_deadline_ns[k] = hold.stop[kind_slot];
}

void finish_nodes(FirmwareConfig& c) {
  c.limits.num_nodes = static_cast<int>(c.nodes.size());
  c.limits.num_buses = static_cast<int>(c.buses.size());
  for (std::size_t k = c.nodes.size(); k < static_cast<std::size_t>(kMaxNodes); ++k)
    c.limits.node_deadline_ns[k] = c.limits.node_stop_deadline_ns[k] = 0;
}

// No "nodes": every node of the protocol (drivers/protocol.h: ids, kAllNodes order) on
// the bus the drivers' default_bus_map() puts it on, /buses/<that index>.
void derive_nodes(FirmwareConfig& c, const HoldDeadlines& hold) {
  namespace proto = stride::drivers::proto;
  const stride::drivers::BusMap map = stride::drivers::default_bus_map();
  if (static_cast<int>(c.buses.size()) != map.num_buses)
    fail("/buses", "without \"nodes\", the buses are the default bus map's " + std::to_string(map.num_buses) +
                       " (drivers/include/stride/drivers/bus_map.h), in its order; got " +
                       std::to_string(c.buses.size()));
  for (int i = 0; i < proto::kNumNodes; ++i) {
    const std::uint8_t id = proto::kAllNodes[static_cast<std::size_t>(i)];
    NodeConfig nc;
    nc.id = id;
    nc.bus = static_cast<std::uint8_t>(map.bus_of(id));
    if (i < kNumJoints) {
      nc.kind = NodeKind::kJoint;
      nc.index = static_cast<std::uint8_t>(i);
      nc.name = kJointNames[static_cast<std::size_t>(i)];
    } else if (id == proto::kImuNode) {
      nc.kind = NodeKind::kImu;
      nc.name = "imu";
    } else {
      nc.kind = NodeKind::kFoot;
      nc.index = id == proto::kFootLeftNode ? 0 : 1;
      nc.name = nc.index == 0 ? "foot_left" : "foot_right";
    }
    set_deadline(c, nc, hold);
    c.nodes.push_back(nc);
  }
  finish_nodes(c);
}

void read_nodes(Object& o, FirmwareConfig& c, const HoldDeadlines& hold) {
  if (!o.has("nodes")) {
    derive_nodes(c, hold);
    return;
  }
  const json& n = o.at("nodes");
  if (!n.is_array() || n.empty()) fail("/nodes", "expected a non-empty array of nodes");
  if (n.size() > static_cast<std::size_t>(kMaxNodes))
    fail("/nodes", "at most " + std::to_string(kMaxNodes) + " nodes");
  std::array<bool, kNumJoints> joint_seen{};
  std::array<bool, kNumFeet> foot_seen{};
  bool imu_seen = false;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = "/nodes/" + std::to_string(i);
    Object no(n[i], p, kComments);
    NodeConfig nc;
    nc.name = no.text("name");
    const std::string kind = no.text("kind");
    nc.id = static_cast<std::uint8_t>(no.integer("id", 1, 127));
    const std::string bus = no.text("bus");
    bool found = false;
    for (std::size_t b = 0; b < c.buses.size(); ++b)
      if (c.buses[b].name == bus) {
        nc.bus = static_cast<std::uint8_t>(b);
        found = true;
      }
    if (!found) fail(p + "/bus", "no bus named \"" + bus + "\" in /buses");
    for (const auto& other : c.nodes)
      if (other.bus == nc.bus && other.id == nc.id)
        fail(p + "/id", "node id " + std::to_string(nc.id) + " is already used on bus " + bus + " by \"" +
                            other.name + "\"");
    if (kind == "joint") {
      nc.kind = NodeKind::kJoint;
      const int j = joint_index(no.text("joint"), p + "/joint");
      if (joint_seen[j]) fail(p + "/joint", std::string("joint ") + kJointNames[j] + " has two nodes");
      joint_seen[j] = true;
      nc.index = static_cast<std::uint8_t>(j);
    } else if (kind == "imu") {
      nc.kind = NodeKind::kImu;
      if (imu_seen) fail(p + "/kind", "a second IMU node");
      imu_seen = true;
    } else if (kind == "foot") {
      nc.kind = NodeKind::kFoot;
      const std::string side = no.text("side");
      if (side != "left" && side != "right") fail(p + "/side", "must be \"left\" or \"right\"");
      nc.index = side == "left" ? 0 : 1;
      if (foot_seen[nc.index]) fail(p + "/side", "a second " + side + " foot sensor");
      foot_seen[nc.index] = true;
    } else {
      fail(p + "/kind", "unknown node kind \"" + kind + "\" (joint, imu, foot)");
    }
    set_deadline(c, nc, hold);
    if (no.has("deadline_ms")) {
      nc.deadline_ns = static_cast<std::int64_t>(no.number("deadline_ms", 0.1, 1000.0) * 1e6);
      c.limits.node_deadline_ns[c.nodes.size()] = nc.deadline_ns;
    }
    no.done();
    c.nodes.push_back(nc);
  }
  for (int j = 0; j < kNumJoints; ++j)
    if (!joint_seen[j]) fail("/nodes", std::string("no node serves joint ") + kJointNames[j]);
  if (!imu_seen) fail("/nodes", "no IMU node");
  for (int f = 0; f < kNumFeet; ++f)
    if (!foot_seen[f]) fail("/nodes", std::string("no ") + (f == 0 ? "left" : "right") + " foot sensor node");
  finish_nodes(c);
}

FirmwareConfig walk(const json& root) {
  FirmwareConfig c;
  Object o(root, "", kComments);
  jr::read_params(o, top_params(), c);
  if (!(c.v_des_min_mps <= c.v_des_mps && c.v_des_mps <= c.v_des_max_mps))
    fail("/v_des_mps", "must lie in [v_des_min_mps, v_des_max_mps]");
  // Optional sections: the core's tunables; absent keys keep the core's defaults.
  if (o.has("walk")) read_walk(o.child("walk"), c.walk);
  if (o.has("estimator")) read_estimator(o.child("estimator"), c.estimator);
  if (o.has("lowlevel")) {
    Object l = o.child("lowlevel");
    jr::read_params(l, lowlevel_params(), c.lowlevel);
    l.done();
  }
  if (o.has("coordinator")) {
    Object k = o.child("coordinator");
    jr::read_params(k, coordinator_params(), c.coordinator);
    k.done();
  }
  if (o.has("standing")) {
    Object k = o.child("standing");
    jr::read_params(k, standing_params(), c.standing);
    k.done();
  }
  {
    Object r = o.child("rt");
    jr::read_params(r, rt_params(), c);
    if (static_cast<std::int64_t>(c.rt.warm_lead_us) * 1000 >= c.period_ns / 2)
      fail("/rt/warm_lead_us", "must be shorter than half the period");
    r.done();
  }
  {
    Object l = o.child("log");
    jr::read_params(l, log_params(), c);
    if (c.log_ring_records & (c.log_ring_records - 1)) fail("/log/ring_records", "must be a power of two");
    l.done();
  }
  read_buses(o, c);
  const HoldDeadlines hold = read_supervisor(o.child("supervisor"), c);
  {  // joints: an object keyed by joint name, every joint required
    Object jo = o.child("joints");
    for (int j = 0; j < kNumJoints; ++j) read_joint(jo.child(kJointNames[j]), c.joints[j], kJointNames[j]);
    jo.done();
    for (int j = 0; j < kNumJoints; ++j) c.limits.joints[j] = c.joints[j].limits;
  }
  read_nodes(o, c, hold);
  o.done();
  if (sv::validate(c.limits) != stride::core::Status::kOk)
    fail("/supervisor", "the supervisor limits are inconsistent");
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    if (c.nodes[k].deadline_ns < c.period_ns)
      fail("/nodes/" + std::to_string(k) + "/deadline_ms", "deadline shorter than one control period");
  }
  return c;
}

}  // namespace

std::string config_reference_markdown() {
  std::string md;
  const auto section = [&md](const std::string& title, const std::string& table) {
    md += "### " + title + "\n\n" + table + "\n";
  };
  section("top level", jr::reference_markdown(top_params(), ""));
  section("`walk` (optional): the gait state machine (`core::gait::GaitConfig`) and its step planner",
          jr::reference_markdown(walk_params(), "walk."));
  section("`walk.dcm` (optional): the DCM planner (`core::dcm::DcmConfig`, core/dcm/README.md)",
          jr::reference_markdown(dcm_params(), "walk.dcm."));
  section("`estimator` (optional): the state estimator (`core::estimation::EstimatorConfig`)",
          jr::reference_markdown(estimator_params(), "estimator."));
  section(
      "`lowlevel` (optional): the low level (`core::lowlevel::LowLevelConfig`; `weights_*` are its DBFC "
      "weights, `mu` .. `infeasible_tol_N` and `cop_margin` its force distribution)",
      jr::reference_markdown(lowlevel_params(), "lowlevel."));
  section(
      "`coordinator` (optional): the ICS coordinator (`core::policy::CoordinatorConfig`; `refine_*`, "
      "`terminal_*`, `scan_*`, `fits_*` and `double_support_*` its nested structs)",
      jr::reference_markdown(coordinator_params(), "coordinator."));
  section("`standing` (optional): the standing controller (`core::policy::StandingConfig`)",
          jr::reference_markdown(standing_params(), "standing."));
  section("`rt`: the RT thread", jr::reference_markdown(rt_params(), "rt."));
  section("`log`", jr::reference_markdown(log_params(), "log."));
  section(
      "`supervisor`; also `hold_cycles.{drive,imu,foot}` (optional, integers [0, 400]: per node kind, the "
      "cycles a lost or rejected sample is held; sets that kind's deadline to (hold + 1.5) periods) and "
      "`stop_hold_cycles.{drive,imu,foot}` (optional, the same: up to this bound a node past its deadline "
      "asks for a controlled stop into stand instead of a safe stop)",
      jr::reference_markdown(supervisor_params(), "supervisor."));
  section("`joints.<name>`: every joint of `kJointNames` (l_hip_x .. r_foot_pitch), each required",
          jr::reference_markdown(joint_params(), "joints.<name>."));
  md +=
      "### `buses[]` and `nodes[]`\n\n"
      "`buses[]`: `name` (1..15 characters, unique), `kind` (`socketcan`, `virtual`, `inprocess`; default "
      "`socketcan`), `bitrate_bps` (integer [10000, 8000000], default 1000000), `fd` (default false); at "
      "most " +
      std::to_string(kMaxBuses) +
      ".\n\n"
      "`nodes[]` (optional): absent, every node of the CAN protocol (drivers/PROTOCOL.md: joints 1..12 in "
      "actuator order named as `joints`, `imu` 32, `foot_left` 33, `foot_right` 34) on the bus the drivers' "
      "`default_bus_map()` puts it on, `buses[]` then being that map's buses in its order (their names and "
      "kinds "
      "are the file's). Given, it replaces that (a robot wired otherwise): `name`, `kind` (`joint` with "
      "`joint` a joint name, `imu`, or `foot` with `side` `left` or "
      "`right`), `id` (1..127, unique per bus), `bus` (a name in `buses[]`), optional `deadline_ms` [0.1, "
      "1000] "
      "(not under one period); every joint, the IMU and both foot sensors exactly once.\n";
  return md;
}

ConfigResult parse_config(const std::string& text, const std::string& name) {
  ConfigResult r;
  r.error.file = name;
  json root;
  jr::Position at;
  if (!jr::parse(text, root, &at, &r.error.reason)) {
    r.error.line = at.line;
    r.error.column = at.column;
    return r;
  }
  try {
    r.config = walk(root);
    r.config->source = name;
  } catch (const jr::FieldError& f) {
    const jr::Position p = jr::position_of(text, f.ptr);
    r.error.line = p.line;
    r.error.column = p.column;
    r.error.path = f.ptr.empty() ? "/" : f.ptr;
    r.error.reason = f.what;
  } catch (const json::exception& e) {
    r.error.reason = e.what();
  }
  return r;
}

ConfigResult load_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigResult r;
    r.error.file = path;
    r.error.reason = "cannot open the file";
    return r;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

}  // namespace stride::firmware
