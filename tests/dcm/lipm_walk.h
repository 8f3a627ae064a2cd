#pragma once
// A LIPM point mass walked by the DCM planner at 400 Hz (tests and benchmark):
// the CoM moves by the LIPM with the CoP the planner's cddot_des implies (held
// over four sub-steps per cycle, and checked to lie within the support), the
// swing foot follows pddot_swing_des, the swing foot touches down and the
// trailing foot lifts off when the planner says transition_due. Starts standing,
// feet 0.2 m apart, the right foot lifting first; v_des ramps at 0.5 m/s^2.
#include <algorithm>
#include <cmath>
#include <vector>

#include "stride/core/dcm/dcm_planner.h"

namespace stride::test {
using stride::core::Status;
using stride::core::dcm::DcmConfig;
using stride::core::dcm::DcmPlanner;
namespace gait = stride::core::gait;
using stride::core::policy::CoordinatorOutputs;
using stride::core::policy::Phase;
using stride::core::policy::Side;

struct Push {
  double t_s;
  double dv_mps[2];  // CoM velocity change (world)
};

struct WalkResult {
  bool fell = false;
  double t_end_s = 0.0;
  int steps = 0;
  int cop_violations = 0;
  double max_landing_error_m = 0.0;  // |swing foot - planned place| at touchdown
  double max_touchdown_speed_mps = 0.0;
  double min_swing_apex_m = 1e9;  // the lowest apex of a swing
  double min_z_m = 0.0;
  std::vector<double> step_len_m, step_width_m, step_time_s, ds_time_s, t_touchdown_s;
  std::vector<double> com_x_m, t_s;  // per cycle
};

inline WalkResult walk(DcmPlanner& pl, double duration_s, double v_des, const std::vector<Push>& pushes,
                       std::vector<gait::StepPlanInputs>* record = nullptr) {
  const double dt = 1.0 / 400.0;
  const int kSub = 4;
  const double w = pl.omega_1ps(), w2 = w * w;
  const DcmConfig& cfg = pl.config();
  WalkResult r;
  double c[2] = {0.0, 0.0}, cd[2] = {0.0, 0.0};
  double foot[2][3] = {{0.0, 0.1, 0.0}, {0.0, -0.1, 0.0}};  // left, right (world)
  double foot_v[2][3] = {};
  Side stance = Side::kLeft;  // the next stance foot: the right foot lifts first
  Phase phase = Phase::kDoubleSupport;
  double t = 0.0, t_phase = 0.0, v_cmd = 0.0, apex = 0.0;
  std::size_t next_push = 0;
  pl.on_phase_change(phase, stance);
  while (t < duration_s) {
    if (next_push < pushes.size() && t >= pushes[next_push].t_s) {
      cd[0] += pushes[next_push].dv_mps[0];
      cd[1] += pushes[next_push].dv_mps[1];
      ++next_push;
    }
    v_cmd = std::min(v_des, v_cmd + 0.5 * dt);  // the gait's ramp
    const int st = stance == Side::kLeft ? 0 : 1, sw = 1 - st;
    gait::StepPlanInputs in;
    in.state.phase = phase;
    in.state.stance = stance;
    for (int k = 0; k < 2; ++k) {
      in.state.c_m[k] = c[k] - foot[st][k];
      in.state.cdot_mps[k] = cd[k];
    }
    if (phase == Phase::kSingleSupport) {
      for (int k = 0; k < 3; ++k) {
        in.state.p_swing_m[k] = foot[sw][k] - (k < 2 ? foot[st][k] : 0.0);
        in.state.pdot_swing_mps[k] = foot_v[sw][k];
      }
    }
    in.v_des_mps = v_cmd;
    in.time_in_phase_s = t_phase;
    if (record != nullptr) record->push_back(in);
    CoordinatorOutputs out;
    if (pl.plan(in, out) != Status::kOk) {
      r.fell = true;
      break;
    }
    // The CoP the command implies, which must lie in the support.
    double cop[2];
    for (int k = 0; k < 2; ++k) cop[k] = c[k] - out.cddot_des_mps2[k] / w2;
    const double ex = cop[0] - foot[st][0], ey = cop[1] - foot[st][1];
    bool in_support =
        std::abs(ex) <= cfg.cop_half_length_m + 1e-9 && std::abs(ey) <= cfg.cop_half_width_m + 1e-9;
    if (phase == Phase::kDoubleSupport && !in_support) {
      // Within the two feet's hull: the foot box at some point of the segment
      // between them (sampled finely). The planner knows the other foot as of its
      // last single-support cycle, one swing-foot step (< 3 mm) before touchdown.
      const double ox = foot[sw][0] - foot[st][0], oy = foot[sw][1] - foot[st][1];
      const double tol = 3e-3;
      for (int j = 0; j <= 2000 && !in_support; ++j) {
        const double l = j / 2000.0;
        in_support = std::abs(ex - l * ox) <= cfg.cop_half_length_m + tol &&
                     std::abs(ey - l * oy) <= cfg.cop_half_width_m + tol;
      }
    }
    if (!in_support) ++r.cop_violations;

    for (int i = 0; i < kSub; ++i) {
      const double h = dt / kSub;
      for (int k = 0; k < 2; ++k) {
        const double a = w2 * (c[k] - cop[k]);
        c[k] += h * cd[k] + 0.5 * h * h * a;
        cd[k] += h * a;
      }
      if (phase == Phase::kSingleSupport) {
        for (int k = 0; k < 3; ++k) {
          foot[sw][k] += h * foot_v[sw][k] + 0.5 * h * h * out.pddot_swing_des_mps2[k];
          foot_v[sw][k] += h * out.pddot_swing_des_mps2[k];
        }
      }
    }
    t += dt;
    t_phase += dt;
    r.com_x_m.push_back(c[0]);
    r.t_s.push_back(t);
    if (phase == Phase::kSingleSupport) {
      apex = std::max(apex, foot[sw][2]);
      r.min_z_m = std::min(r.min_z_m, foot[sw][2]);
    }

    if (std::hypot(c[0] - foot[st][0], c[1] - foot[st][1]) > 0.8) {
      r.fell = true;
      break;
    }
    if (out.transition_due) {
      if (phase == Phase::kSingleSupport) {
        const double err =
            std::hypot(foot[sw][0] - foot[st][0] - out.x_td_m, foot[sw][1] - foot[st][1] - out.y_td_m);
        r.max_landing_error_m = std::max(r.max_landing_error_m, std::max(err, std::abs(foot[sw][2])));
        r.max_touchdown_speed_mps =
            std::max(r.max_touchdown_speed_mps,
                     std::sqrt(foot_v[sw][0] * foot_v[sw][0] + foot_v[sw][1] * foot_v[sw][1] +
                               foot_v[sw][2] * foot_v[sw][2]));
        r.min_swing_apex_m = std::min(r.min_swing_apex_m, apex);
        r.step_len_m.push_back(foot[sw][0] - foot[st][0]);
        r.step_width_m.push_back(std::abs(foot[sw][1] - foot[st][1]));
        r.step_time_s.push_back(t_phase);
        r.t_touchdown_s.push_back(t);
        foot[sw][2] = 0.0;
        for (double& v : foot_v[sw]) v = 0.0;
        stance = stance == Side::kLeft ? Side::kRight : Side::kLeft;
        phase = Phase::kDoubleSupport;
        ++r.steps;
      } else {
        r.ds_time_s.push_back(t_phase);
        phase = Phase::kSingleSupport;
        apex = 0.0;
      }
      t_phase = 0.0;
      pl.on_phase_change(phase, stance);
    }
  }
  r.t_end_s = t;
  return r;
}

}  // namespace stride::test
