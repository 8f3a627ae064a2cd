#include "stride/firmware/core_walk.h"

#include "stride/firmware/core_measurements.h"

#include <algorithm>
#include <cmath>
#include <new>

namespace stride::firmware {

using stride::core::Status;
namespace cp = stride::core::policy;
namespace mdl = stride::core::model;

namespace {

constexpr int other(cp::Side s) noexcept { return s == cp::Side::kLeft ? 1 : 0; }
constexpr int idx(cp::Side s) noexcept { return s == cp::Side::kLeft ? 0 : 1; }

}  // namespace

CoreWalkController::CoreWalkController(const cp::Coordinator* coordinator, const WalkConfig& config)
    : coord_(coordinator), cfg_(config), est_(model_), ll_(model_) {
  dry_.storage = ::operator new(sizeof(CoreWalkController), std::align_val_t{alignof(CoreWalkController)});
}

CoreWalkController::DryCopy::~DryCopy() {
  if (live != nullptr) live->~CoreWalkController();
  if (storage != nullptr) ::operator delete(storage, std::align_val_t{alignof(CoreWalkController)});
}

void CoreWalkController::warm(const ControlContext& next) noexcept {
  if (!ready_ || dry_.storage == nullptr) return;
  if (dry_.live != nullptr) dry_.live->~CoreWalkController();
  // The copy's estimator and low level refer to this object's model (a const
  // reference copied with them); it lives no longer than this object.
  dry_.live = new (dry_.storage) CoreWalkController(*this);
  Torques scratch{};
  (void)dry_.live->step(next, scratch);
}

void CoreWalkController::convert(const ControlContext& ctx) noexcept { to_core_measurements(ctx, em_); }

void CoreWalkController::enter(const ControlContext& ctx, const Torques&) noexcept {
  convert(ctx);
  ready_ = coord_ != nullptr && coord_->ready() && est_.reset(em_) == Status::kOk;
  ll_.reset();
  tel_ = WalkTelemetry{};
  stopping_ = false;
  stopped_ = false;
  phase_start_s_ = em_.t_s;
  max_swing_height_m_ = 0.0;
  if (!ready_) return;
  const auto& e = est_.estimate();
  heading_rad_ = e.heading_rad;
  // Start in double support. The next stance foot is the one nearer the CoM
  // along the lateral axis, so the first swing unloads the lighter leg.
  const double s = std::sin(heading_rad_), c = std::cos(heading_rad_);
  auto lateral = [&](const mdl::Vec3& p) { return -s * (p.x() - e.com_W_m.x()) + c * (p.y() - e.com_W_m.y()); };
  tel_.stance = std::fabs(lateral(e.p_W_foot_m[1])) < std::fabs(lateral(e.p_W_foot_m[0])) ? cp::Side::kRight
                                                                                          : cp::Side::kLeft;
  tel_.phase = cp::Phase::kDoubleSupport;
}

void CoreWalkController::liftoff(double t_s) noexcept {
  tel_.phase = cp::Phase::kSingleSupport;
  td_latched_ = false;
  phase_start_s_ = t_s;
  max_swing_height_m_ = 0.0;
}

void CoreWalkController::touchdown(double t_s) noexcept {
  tel_.stance = tel_.stance == cp::Side::kLeft ? cp::Side::kRight : cp::Side::kLeft;
  tel_.phase = cp::Phase::kDoubleSupport;
  phase_start_s_ = t_s;
  ++tel_.steps;
}

Status CoreWalkController::step(const ControlContext& ctx, Torques& tau_out) noexcept {
  convert(ctx);
  if (!ready_) return Status::kNotReady;
  if (const Status s = est_.update(em_); s != Status::kOk) return s;
  const auto& e = est_.estimate();
  const double t_s = em_.t_s;
  const double dt_s = ctx.dt_s;

  // Commanded speed: the operator's v_des (0 once stopping), ramped if configured.
  const double v_target = stopping_ ? 0.0 : ctx.v_des_mps;
  if (cfg_.v_des_ramp_mps2 > 0.0) {
    const double dv_max = cfg_.v_des_ramp_mps2 * dt_s;
    const double dv = v_target - tel_.v_cmd_mps;
    tel_.v_cmd_mps += dv > dv_max ? dv_max : (dv < -dv_max ? -dv_max : dv);
  } else {
    tel_.v_cmd_mps = v_target;
  }
  tel_.sagittal_index = coord_->sagittal_index_for(tel_.v_cmd_mps);

  // The phase logic: at most one transition per cycle, after which this
  // cycle's control is computed in the new phase (2 passes, bounded).
  const double cs = std::cos(heading_rad_), sn = std::sin(heading_rad_);
  auto to_h = [&](const mdl::Vec3& w, double* out2) {
    out2[0] = cs * w.x() + sn * w.y();
    out2[1] = -sn * w.x() + cs * w.y();
  };
  cp::CoordinatorOutputs& out = tel_.out;
  bool single = false;
  bool lifted_now = false;  // this cycle's pass 0 lifted off (pass 1 checks the swing it starts)
  const double phase_start_before_s = phase_start_s_;
  int sw = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const int st = idx(tel_.stance);
    sw = other(tel_.stance);
    single = tel_.phase == cp::Phase::kSingleSupport;
    tel_.time_in_phase_s = t_s - phase_start_s_;
    const bool may_switch = pass == 0;

    // Touchdown: the swing foot's sensor sees the ground after a real swing.
    if (single) {
      const double h = e.p_W_foot_m[sw].z();
      if (h > max_swing_height_m_) max_swing_height_m_ = h;
      if (may_switch && e.contact[sw] && tel_.time_in_phase_s >= cfg_.min_swing_s &&
          max_swing_height_m_ >= cfg_.min_clearance_m) {
        touchdown(t_s);
        continue;
      }
      // An aborted swing: the lifted foot never cleared the ground, still
      // carries load, and the coordinator (last cycle) now plans its touchdown
      // sooner than the shortest swing: it would be dragged on the ground as a
      // swing foot. Back to double support on the same stance foot.
      if (may_switch && cfg_.abort_unclear_swing && e.contact[sw] && max_swing_height_m_ < cfg_.min_clearance_m &&
          out.t_decision_s < cfg_.min_planned_swing_s) {
        tel_.phase = cp::Phase::kDoubleSupport;
        phase_start_s_ = t_s;
        ++tel_.aborted_swings;
        continue;
      }
      if (tel_.time_in_phase_s > cfg_.max_swing_s) return Status::kInfeasible;
    } else if (!stopping_ && tel_.time_in_phase_s > cfg_.max_double_support_s) {
      return Status::kInfeasible;
    }

    // Coordinator inputs, heading frame, origin at the stance foot.
    cp::CoordinatorInputs in;
    in.phase = tel_.phase;
    in.stance = tel_.stance;
    in.sagittal_index = tel_.sagittal_index;
    to_h(e.com_W_m - e.p_W_foot_m[st], in.c_m);
    to_h(e.comdot_W_mps, in.cdot_mps);
    if (single) {
      to_h(e.p_W_foot_m[sw] - e.p_W_foot_m[st], in.p_swing_m);
      to_h(e.v_W_foot_mps[sw], in.pdot_swing_mps);
      in.p_swing_m[2] = e.p_W_foot_m[sw].z() - e.p_W_foot_m[st].z();
      in.pdot_swing_mps[2] = e.v_W_foot_mps[sw].z();
      if (tel_.v_cmd_mps <= cfg_.reach_bound_max_v_des_mps) in.max_step_ahead_of_com_m = cfg_.max_step_ahead_of_com_m;
    } else {
      in.time_in_phase_s = tel_.time_in_phase_s;
    }
    const Status cs_st = coord_->step(in, ws_, out);
    if (cs_st != Status::kOk && cs_st != Status::kOutOfRange) return cs_st;

    // A lift-off whose swing the single-support search would end at once (t_td*
    // shorter than the shortest swing a touchdown counts after) is not started:
    // the double-support tables price only the stance axes and may lift off
    // although the five-subsystem search then prefers to put the foot straight
    // back (after an early touchdown, with the CoM still behind the new stance
    // foot). Such a "swing" drags the loaded foot on the ground. Stay in double
    // support with pass 0's control; the check repeats every cycle.
    if (lifted_now && out.t_decision_s < cfg_.min_planned_swing_s) {
      tel_.phase = cp::Phase::kDoubleSupport;
      phase_start_s_ = phase_start_before_s;
      tel_.time_in_phase_s = t_s - phase_start_s_;
      out = dbl_out_;
      single = false;
      ++tel_.deferred_liftoffs;
      break;
    }

    // Latched sagittal touchdown place: once the planned touchdown is closer
    // than latch_touchdown_x_s, x_td* is held and the swing foot's x goes there
    // on the coordinator's own analytic terminal controller (minimum-effort
    // cubic, zero touchdown velocity) over the latched time (or the current
    // t_td*, if later). Unlatched, t_td* can recede at a terminal sample
    // (0.04 s) while x_td* still moves forward: after a right push late in the
    // left swing the right foot landed at 3 m/s and slid, the estimator (stance
    // feet at rest) saw the CoM move backward at 1 m/s, and the sagittal value
    // went to its fall level. y and z stay the coordinator's: the lateral
    // target must still widen late after a side push (the 30 N s left push).
    if (single && cfg_.latch_touchdown_x_s > 0.0) {
      if (!td_latched_ && out.t_decision_s < cfg_.latch_touchdown_x_s) {
        td_latched_ = true;
        td_x_m_ = out.x_td_m;
        td_t_s_ = t_s + out.t_decision_s;
      }
      if (td_latched_) {
        const double T = std::max(td_t_s_ - t_s, out.t_decision_s);
        out.pddot_swing_des_mps2[0] =
            coord_->terminal_accel(0, static_cast<float>(in.p_swing_m[0] - td_x_m_),
                                   static_cast<float>(in.pdot_swing_mps[0]), static_cast<float>(T));
        out.x_td_m = td_x_m_;
      }
    }

    // Stopped: in double support, slow, and asked to stop. Stay in double support.
    const double speed = std::hypot(e.comdot_W_mps.x(), e.comdot_W_mps.y());
    if (stopping_ && !single && speed < cfg_.stop_speed_mps) stopped_ = true;

    // Lift-off when the coordinator's t_t* is due (not once stopped), or when
    // the trailing leg nears full extension: the double-support tables know
    // nothing of the leg's reach, and a trailing knee driven straight (a long
    // step after a push, 0.52 -> 0.05 rad in a 0.17 s double support) saturated
    // the torques and tripped on joint velocity at the lift-off.
    const bool out_of_reach =
        cfg_.liftoff_knee_rad > 0.0 && e.q[mdl::q_knee(static_cast<mdl::Side>(sw))] < cfg_.liftoff_knee_rad;
    if (may_switch && !single && !stopped_ && (out.transition_due || out_of_reach) &&
        tel_.time_in_phase_s >= cfg_.min_double_support_s) {
      if (!out.transition_due) ++tel_.reach_liftoffs;
      if (cfg_.min_planned_swing_s > 0.0) {
        dbl_out_ = out;
        lifted_now = true;
      }
      liftoff(t_s);
      continue;
    }
    break;
  }

  stride::core::lowlevel::LowLevelCommand cmd;
  cmd.cddot_x_des_mps2 = cs * out.cddot_des_mps2[0] - sn * out.cddot_des_mps2[1];
  cmd.cddot_y_des_mps2 = sn * out.cddot_des_mps2[0] + cs * out.cddot_des_mps2[1];
  cmd.torso_yaw_des_rad = heading_rad_;
  cmd.attitude_priority_scale = tel_.v_cmd_mps <= cfg_.attitude_priority_max_v_des_mps ? 1.0 : 0.0;
  if (single) {
    double az = out.pddot_swing_des_mps2[2];
    if (out.transition_due && !e.contact[sw]) az -= cfg_.seek_ground_mps2;  // overdue: find the ground
    cmd.pddot_swing_des_W_mps2 = mdl::Vec3(cs * out.pddot_swing_des_mps2[0] - sn * out.pddot_swing_des_mps2[1],
                                           sn * out.pddot_swing_des_mps2[0] + cs * out.pddot_swing_des_mps2[1], az);
    cmd.lift[static_cast<std::size_t>(sw)] = true;
  }
  const Status s = ll_.step(e, est_.data(), cmd, dt_s, ll_out_);
  if (s == Status::kNonFinite) return s;
  tau_out = ll_out_.tau_Nm;
  return Status::kOk;
}

}  // namespace stride::firmware
