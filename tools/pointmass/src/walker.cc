#include "stride/pointmass/walker.h"

#include <cmath>

namespace stride::pointmass {

namespace {
constexpr double kDt_s = 1.0 / 400.0;
constexpr int idx(cp::Side s) { return s == cp::Side::kLeft ? 0 : 1; }
}  // namespace

cg::GaitConfig walker_gait_config() noexcept {
  cg::GaitConfig g;
  g.liftoff_knee_rad = 0.0;     // no knee, no reach limit of a leg
  g.min_clearance_m = 0.0;      // exact contact (z <= 0): no sensor still loaded while the foot lifts
  g.latch_touchdown_x_s = 0.0;  // exact estimate: no landing slip for the x_td latch to guard against
  return g;
}

PointMassWalker::PointMassWalker(const cp::Coordinator& c, const cg::GaitConfig& config)
    : c_(c), cfg_(config), planner_(&c) {
  e_.q.setZero();
  e_.u.setZero();
  e_.R_WT.setIdentity();
  e_.p_W_torso_m.setZero();
  e_.v_W_torso_mps.setZero();
  e_.omega_W_torso_radps.setZero();
  e_.c_ics_m.setZero();
  e_.cdot_ics_mps.setZero();
  e_.p_ics_swing_m.setZero();
  e_.v_ics_swing_mps.setZero();
  estimate(e_);
  cg::gait_reset(e_, s.t_s, gait_);
  s.phase = gait_.telemetry.phase;
  s.stance = gait_.telemetry.stance;
}

void PointMassWalker::estimate(core::estimation::Estimate& e) const {
  const double h = c_.config().lipm_height_m;
  e.com_W_m = core::model::Vec3(s.c_w[0], s.c_w[1], h);
  e.comdot_W_mps = core::model::Vec3(s.cdot_w[0], s.cdot_w[1], 0.0);
  for (int f = 0; f < 2; ++f) {
    e.p_W_foot_m[f] = core::model::Vec3(s.foot_w[f][0], s.foot_w[f][1], s.foot_w[f][2]);
    e.v_W_foot_mps[f] = core::model::Vec3(s.foot_v[f][0], s.foot_v[f][1], s.foot_v[f][2]);
    e.contact[f] = s.foot_w[f][2] <= 0.0;  // on the ground
  }
  e.phase = s.phase;
  e.stance = s.stance;
  e.heading_rad = 0.0;
}

bool PointMassWalker::step() {
  if (s.fallen) return false;
  estimate(e_);
  core::lowlevel::LowLevelCommand cmd;
  const cg::GaitInputs gin{s.t_s, kDt_s, v_des_mps};
  const core::Status st = cg::gait_step(cfg_, e_, gin, planner_, gait_, gait_ws_, cmd);
  if (st != core::Status::kOk) {
    s.fault = st;
    s.fallen = true;
    s.stalled = st == core::Status::kInfeasible && gait_.telemetry.phase == cp::Phase::kDoubleSupport;
    return false;
  }
  if (gait_.telemetry.out.status == core::Status::kOutOfRange) ++out_of_range_cycles;

  // The gait's transition this cycle, applied to the feet.
  const cg::GaitTelemetry& tel = gait_.telemetry;
  if (s.phase == cp::Phase::kSingleSupport && tel.phase == cp::Phase::kDoubleSupport) {
    const int sw = 1 - idx(s.stance);
    s.foot_w[sw][2] = 0.0;  // down where it is
    for (double& v : s.foot_v[sw]) v = 0.0;
    if (tel.stance != s.stance) {  // touchdown: the swing foot becomes the stance foot
      touchdown_times.push_back(s.t_s);
      touchdown_cx.push_back(s.c_w[0]);
      step_width.push_back(std::fabs(s.foot_w[sw][1] - s.foot_w[idx(s.stance)][1]));
      ++s.steps;
    }
  } else if (s.phase == cp::Phase::kDoubleSupport && tel.phase == cp::Phase::kSingleSupport) {
    liftoff_times.push_back(s.t_s);
  }
  s.phase = tel.phase;
  s.stance = tel.stance;

  integrate(cmd);
  s.t_s += kDt_s;
  record();
  return check_fall();
}

void PointMassWalker::integrate(const core::lowlevel::LowLevelCommand& cmd) {
  const double w2 = c_.config().omega_sq_1ps2;
  const double w = std::sqrt(w2);
  const double* p = s.stance_w();
  const bool single = s.phase == cp::Phase::kSingleSupport;
  const double acc[2] = {cmd.cddot_x_des_mps2, cmd.cddot_y_des_mps2};
  for (int a = 0; a < 2; ++a) {
    const double c0 = s.c_w[a] - p[a], v0 = s.cdot_w[a];
    double c1, v1;
    if (single) {
      // The CoP offset the commanded acceleration implies, held over the cycle.
      const double u = acc[a] - w2 * c0;
      const double ch = std::cosh(w * kDt_s), sh = std::sinh(w * kDt_s), off = u / w2;
      c1 = -off + (c0 + off) * ch + v0 / w * sh;
      v1 = (c0 + off) * w * sh + v0 * ch;
    } else {
      const double u = acc[a];
      c1 = c0 + v0 * kDt_s + 0.5 * u * kDt_s * kDt_s;
      v1 = v0 + u * kDt_s;
    }
    s.c_w[a] = p[a] + c1;
    s.cdot_w[a] = v1;
  }
  if (single) {
    const int sw = 1 - idx(s.stance);
    double* f = s.foot_w[sw];
    double* fv = s.foot_v[sw];
    for (int a = 0; a < 3; ++a) {
      const double pddot = cmd.pddot_swing_des_W_mps2[a];
      f[a] += kDt_s * fv[a] + 0.5 * kDt_s * kDt_s * pddot;
      fv[a] += kDt_s * pddot;
    }
    if (f[2] < 0.0) {  // the ground
      f[2] = 0.0;
      if (fv[2] < 0.0) fv[2] = 0.0;
    }
  }
}

void PointMassWalker::record() {
  const cp::CoordinatorOutputs& o = gait_.telemetry.out;
  WalkerSample r{};
  r.t_s = s.t_s;
  r.phase = s.phase;
  const double* p = s.stance_w();
  for (int a = 0; a < 2; ++a) {
    r.c_rel[a] = s.c_w[a] - p[a];
    r.cdot_w[a] = s.cdot_w[a];
  }
  r.t_decision_s = o.t_decision_s;
  r.x_td_m = o.x_td_m;
  r.y_td_m = o.y_td_m;
  r.values = o.values;
  r.status = o.status;
  log.push_back(r);
}

bool PointMassWalker::check_fall() {
  // Fallen: the CoM far from the stance foot (beyond any table). A phase that
  // never ends is the gait's fault (max_swing_s, max_double_support_s).
  const double* p = s.stance_w();
  const double dx = s.c_w[0] - p[0], dy = s.c_w[1] - p[1];
  if (std::fabs(dx) > 0.6 || std::fabs(dy) > 0.5) s.fallen = true;
  return !s.fallen;
}

std::vector<std::pair<double, double>> step_speeds(const PointMassWalker& w) {
  std::vector<std::pair<double, double>> r;
  for (std::size_t i = 1; i < w.touchdown_times.size(); ++i) {
    const double dt = w.touchdown_times[i] - w.touchdown_times[i - 1];
    if (dt > 0) r.emplace_back(w.touchdown_times[i], (w.touchdown_cx[i] - w.touchdown_cx[i - 1]) / dt);
  }
  return r;
}

}  // namespace stride::pointmass
