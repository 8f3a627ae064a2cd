#pragma once
// The closed-loop point-mass walker (no Simbody): LIPM CoM plus a fully
// actuated point swing foot, stepped at 400 Hz by the ICS coordinator.
//
// World frame: x forward, y left, z up; the ground is z = 0. The CoM moves in
// the horizontal plane at the LIPM height; in single support
//   cddot = omega^2 (c - p_stance) + tau / (m h)      (exact over each 2.5 ms, tau held)
// and in double support cddot = tau / (m h). The swing foot is a double
// integrator driven by the desired acceleration. The walker handles the stance
// switch: at touchdown the swing foot becomes the stance foot (origin shift,
// the coordinator's mirror flips with `stance`), at lift-off the old stance
// foot becomes the swing foot. Test code.
#include <cmath>
#include <cstdio>
#include <vector>

#include "stride/core/policy/coordinator.h"

namespace stride::test {

namespace cp = stride::core::policy;

struct WalkerState {
  double t_s = 0.0;
  cp::Phase phase = cp::Phase::kDoubleSupport;
  cp::Side stance = cp::Side::kLeft;  // single: stance foot; double: the next stance foot
  double stance_w[2]{0.0, 0.1};       // stance foot, world
  double other_w[2]{0.0, -0.1};       // double support: the trailing foot, world
  double c_w[2]{0.0, 0.0};            // CoM, world
  double cdot_w[2]{0.0, 0.0};
  double swing_w[3]{};                // single support: swing foot, world (z = height)
  double swing_v[3]{};
  int steps = 0;                      // touchdowns so far
  double phase_start_s = 0.0;         // time of the last transition
  bool fallen = false;
  bool stalled = false;               // ended because double support never ended
};

/// One record per cycle (for assertions and plots).
struct WalkerSample {
  double t_s;
  cp::Phase phase;
  double c_rel[2], cdot_w[2];
  double t_decision_s, x_td_m, y_td_m;
  cp::SubsystemValues values;
  core::Status status;
};

class PointMassWalker {
 public:
  explicit PointMassWalker(const cp::Coordinator& c) : c_(c) {}

  WalkerState s;
  int sagittal_index = 0;
  cp::CoordinatorOutputs out;
  std::vector<double> touchdown_times;   // world time of each touchdown
  std::vector<double> touchdown_cx;      // CoM world x at each touchdown
  std::vector<double> step_width;        // |y| of the new stance foot relative to the old one
  std::vector<double> liftoff_times;
  int out_of_range_cycles = 0;

  cp::CoordinatorInputs inputs() const {
    cp::CoordinatorInputs in;
    in.phase = s.phase;
    in.stance = s.stance;
    in.sagittal_index = sagittal_index;
    for (int a = 0; a < 2; ++a) {
      in.c_m[a] = s.c_w[a] - s.stance_w[a];
      in.cdot_mps[a] = s.cdot_w[a];
      in.p_swing_m[a] = s.swing_w[a] - s.stance_w[a];
      in.pdot_swing_mps[a] = s.swing_v[a];
    }
    in.p_swing_m[2] = s.swing_w[2];
    in.pdot_swing_mps[2] = s.swing_v[2];
    return in;
  }

  /// One 400 Hz cycle. Returns false once fallen.
  bool step() {
    if (s.fallen) return false;
    constexpr double dt = 1.0 / 400.0;
    const auto& cfg = c_.config();
    const cp::CoordinatorInputs in = inputs();
    const core::Status st = c_.step(in, ws_, out);
    if (st == core::Status::kOutOfRange) ++out_of_range_cycles;
    if (st != core::Status::kOk && st != core::Status::kOutOfRange) {
      s.fallen = true;
      return false;
    }
    // Transitions decided by the coordinator (t* at or below half a cycle).
    if (out.transition_due && s.t_s - s.phase_start_s > 0.02) {
      if (s.phase == cp::Phase::kSingleSupport) touchdown();
      else liftoff();
      return step_dynamics_only();
    }
    const double mh = cfg.mass_kg * cfg.lipm_height_m;
    const double w2 = cfg.omega_sq_1ps2;
    const double w = std::sqrt(w2);
    for (int a = 0; a < 2; ++a) {
      const double tau = a == 0 ? out.tau_y_Nm : out.tau_x_Nm;
      const double u = tau / mh;
      const double c0 = s.c_w[a] - s.stance_w[a], v0 = s.cdot_w[a];
      double c1, v1;
      if (s.phase == cp::Phase::kSingleSupport) {
        const double ch = std::cosh(w * dt), sh = std::sinh(w * dt), off = u / w2;
        c1 = -off + (c0 + off) * ch + v0 / w * sh;
        v1 = (c0 + off) * w * sh + v0 * ch;
      } else {
        c1 = c0 + v0 * dt + 0.5 * u * dt * dt;
        v1 = v0 + u * dt;
      }
      s.c_w[a] = s.stance_w[a] + c1;
      s.cdot_w[a] = v1;
    }
    if (s.phase == cp::Phase::kSingleSupport) {
      for (int a = 0; a < 3; ++a) {
        const double acc = out.pddot_swing_des_mps2[a];
        s.swing_w[a] += dt * s.swing_v[a] + 0.5 * dt * dt * acc;
        s.swing_v[a] += dt * acc;
      }
      if (s.swing_w[2] < 0.0) {  // the ground
        s.swing_w[2] = 0.0;
        if (s.swing_v[2] < 0.0) s.swing_v[2] = 0.0;
      }
    }
    s.t_s += dt;
    record(st);
    return check_fall();
  }

  void push(double dvx, double dvy) {
    s.cdot_w[0] += dvx;
    s.cdot_w[1] += dvy;
  }

  std::vector<WalkerSample> log;

 private:
  bool step_dynamics_only() {
    // Run this cycle's control in the new phase.
    return step();
  }
  void touchdown() {
    // The swing foot lands where it is; it becomes the stance foot.
    touchdown_times.push_back(s.t_s);
    touchdown_cx.push_back(s.c_w[0]);
    step_width.push_back(std::fabs(s.swing_w[1] - s.stance_w[1]));
    s.other_w[0] = s.stance_w[0];
    s.other_w[1] = s.stance_w[1];
    s.stance_w[0] = s.swing_w[0];
    s.stance_w[1] = s.swing_w[1];
    s.stance = s.stance == cp::Side::kLeft ? cp::Side::kRight : cp::Side::kLeft;
    s.phase = cp::Phase::kDoubleSupport;
    s.phase_start_s = s.t_s;
    ++s.steps;
  }
  void liftoff() {
    liftoff_times.push_back(s.t_s);
    s.swing_w[0] = s.other_w[0];
    s.swing_w[1] = s.other_w[1];
    s.swing_w[2] = 0.0;
    s.swing_v[0] = s.swing_v[1] = s.swing_v[2] = 0.0;
    s.phase = cp::Phase::kSingleSupport;
    s.phase_start_s = s.t_s;
  }
  void record(core::Status st) {
    WalkerSample w{};
    w.t_s = s.t_s;
    w.phase = s.phase;
    for (int a = 0; a < 2; ++a) {
      w.c_rel[a] = s.c_w[a] - s.stance_w[a];
      w.cdot_w[a] = s.cdot_w[a];
    }
    w.t_decision_s = out.t_decision_s;
    w.x_td_m = out.x_td_m;
    w.y_td_m = out.y_td_m;
    w.values = out.values;
    w.status = st;
    log.push_back(w);
  }
  bool check_fall() {
    // Fallen: the CoM far from the stance foot (beyond any table) or a
    // single support that never ends.
    const double dx = s.c_w[0] - s.stance_w[0], dy = s.c_w[1] - s.stance_w[1];
    if (std::fabs(dx) > 0.6 || std::fabs(dy) > 0.5) s.fallen = true;
    // A phase that never ends: in single support a fall; in double support the
    // walk has stalled (t_t* stuck at the top of its axis), which also ends the run.
    if (s.t_s - s.phase_start_s > 1.5) {
      s.fallen = true;
      s.stalled = s.phase == cp::Phase::kDoubleSupport;
    }
    return !s.fallen;
  }

  const cp::Coordinator& c_;
  cp::CoordinatorWorkspace ws_;
};

/// Mean forward speed over each full step (touchdown to touchdown): (t_end, v).
inline std::vector<std::pair<double, double>> step_speeds(const PointMassWalker& w) {
  std::vector<std::pair<double, double>> r;
  for (std::size_t i = 1; i < w.touchdown_times.size(); ++i) {
    const double dt = w.touchdown_times[i] - w.touchdown_times[i - 1];
    if (dt > 0) r.emplace_back(w.touchdown_times[i], (w.touchdown_cx[i] - w.touchdown_cx[i - 1]) / dt);
  }
  return r;
}

}  // namespace stride::test
