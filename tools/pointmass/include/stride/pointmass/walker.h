#pragma once
// The closed-loop point-mass walker (no Simbody): a LIPM CoM and two point feet,
// stepped at 400 Hz by the core gait (core/gait) with the ICS coordinator behind
// it (IcsPlanner). A fast LIPM-level check of the tables, the coordinator and the
// gait's transitions; not the robot.
//
// World frame: x forward, y left, z up; the ground is z = 0; the heading is world x.
// Each cycle the walker gives the gait an Estimate of its state (CoM, feet, and
// contact from its ground model: a foot is in contact when it is on the ground),
// and applies the gait's LowLevelCommand:
//  - the CoM moves in the horizontal plane at the LIPM height. The commanded CoM
//    acceleration fixes the held CoP offset u = cddot - omega^2 (c - p_stance)
//    (single support; u = cddot in double support), and the LIPM is integrated
//    exactly over the 2.5 ms with u held;
//  - the swing foot is a double integrator driven by the commanded swing
//    acceleration; the ground stops it (z >= 0);
//  - the phase and stance foot are the gait's: at its touchdown the swing foot
//    becomes the stance foot, at its lift-off the trailing foot becomes the swing
//    foot, and an aborted swing puts the swing foot down where it is.
// GaitConfig (walker_gait_config()): the product's defaults (gait_config.h) except
// what guards the real robot against what a point mass does not have: no knee
// (liftoff_knee_rad 0), exact contact (min_clearance_m 0: a swing counts however
// low the foot went), an exact estimate (latch_touchdown_x_s 0: no landing slip).
#include <cstdio>
#include <vector>

#include "stride/core/estimation/state_estimator.h"
#include "stride/core/gait/gait.h"
#include "stride/core/gait/ics_planner.h"
#include "stride/core/lowlevel/controller.h"
#include "stride/core/policy/coordinator.h"

namespace stride::pointmass {

namespace cp = stride::core::policy;
namespace cg = stride::core::gait;

/// The gait tunables the walker runs with (see the file comment).
cg::GaitConfig walker_gait_config() noexcept;

struct WalkerState {
  double t_s = 0.0;
  cp::Phase phase = cp::Phase::kDoubleSupport;  // the gait's
  cp::Side stance = cp::Side::kLeft;  // the gait's: single: stance foot; double: the next stance foot
  double foot_w[2][3]{{0.0, 0.1, 0.0}, {0.0, -0.1, 0.0}};  // [0] left, [1] right; world
  double foot_v[2][3]{};
  double c_w[2]{0.0, 0.0};  // CoM, world
  double cdot_w[2]{0.0, 0.0};
  int steps = 0;  // touchdowns so far
  bool fallen = false;
  bool stalled = false;  // ended because double support never ended (the gait's max_double_support_s)
  core::Status fault = core::Status::kOk;  // the gait's status when it ended the walk

  const double* stance_w() const { return foot_w[stance == cp::Side::kLeft ? 0 : 1]; }
  const double* swing_w() const { return foot_w[stance == cp::Side::kLeft ? 1 : 0]; }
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
  /// coordinator: built, outlives the walker. config: the gait's tunables.
  explicit PointMassWalker(const cp::Coordinator& c, const cg::GaitConfig& config = walker_gait_config());

  WalkerState s;
  double v_des_mps = 0.0;               ///< the operator's commanded speed (the gait picks the table set)
  std::vector<double> touchdown_times;  // world time of each touchdown
  std::vector<double> touchdown_cx;     // CoM world x at each touchdown
  std::vector<double> step_width;       // |y| of the new stance foot relative to the old one
  std::vector<double> liftoff_times;
  int out_of_range_cycles = 0;
  std::vector<WalkerSample> log;

  /// The coordinator's inputs of the last plan (the state the gait planned from).
  const cp::CoordinatorInputs& inputs() const { return planner_.last.state; }
  /// The coordinator's outputs of the last cycle (as the gait received them).
  const cp::CoordinatorOutputs& out() const { return gait_.telemetry.out; }
  const cg::GaitTelemetry& gait() const { return gait_.telemetry; }
  const cg::GaitConfig& gait_config() const { return cfg_; }

  /// One 400 Hz cycle. Returns false once fallen.
  bool step();
  /// A velocity change of the CoM (a push of impulse m dv).
  void push(double dvx, double dvy) {
    s.cdot_w[0] += dvx;
    s.cdot_w[1] += dvy;
  }

 private:
  // The ICS coordinator behind the gait, keeping the inputs of its last plan.
  struct Planner final : cg::StepPlanner {
    explicit Planner(const cp::Coordinator* c) : ics(c) {}
    core::Status plan(const cg::StepPlanInputs& in, cp::CoordinatorOutputs& out) noexcept override {
      last = in;
      return ics.plan(in, out);
    }
    bool ready() const noexcept override { return ics.ready(); }
    int sagittal_index_for(double v) const noexcept override { return ics.sagittal_index_for(v); }
    cg::IcsPlanner ics;
    cg::StepPlanInputs last{};
  };

  void estimate(core::estimation::Estimate& e) const;
  void integrate(const core::lowlevel::LowLevelCommand& cmd);
  void record();
  bool check_fall();

  const cp::Coordinator& c_;
  cg::GaitConfig cfg_;
  Planner planner_;
  cg::GaitState gait_{};
  cg::GaitWorkspace gait_ws_{};
  core::estimation::Estimate e_{};
};

/// Mean forward speed over each full step (touchdown to touchdown): (t_end, v).
std::vector<std::pair<double, double>> step_speeds(const PointMassWalker& w);

}  // namespace stride::pointmass
