#pragma once
/// @file walk_replay.h
/// Record what walk mode's controller is fed in a run (RunOptions::wrap_walk),
/// then feed it again to a fresh controller: the walk controller is
/// deterministic, so the replay must give the recorded torques bit for bit, and
/// its time per step is the code's own cost with the CPU and caches to itself
/// (no simulator between the cycles). Test-rig code (not RT: the recorder grows
/// a vector unless reserved), used by stride-walk-timing, stride-jitter and the
/// tests (stride_firmware_testing).
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/core_tables.h"
#include "stride/firmware/core_walk.h"

namespace stride::firmware {

/// A ModeController decorator that records the first walk entry (enter()) and
/// every step up to the first stop request: the context, a copy of the
/// measurements, and the torques and status the wrapped controller returned.
class WalkRecorder final : public ModeController {
 public:
  struct Step {
    Measurements m;
    ControlContext ctx;  ///< ctx.m is rebound to `m` on replay
    Torques tau;
    stride::core::Status status;
  };
  explicit WalkRecorder(ModeController& inner, std::size_t reserve_steps = 0) : inner_(inner) {
    steps.reserve(reserve_steps);
  }
  [[nodiscard]] const char* name() const noexcept override { return inner_.name(); }
  [[nodiscard]] bool is_adapter() const noexcept override { return inner_.is_adapter(); }
  void enter(const ControlContext& ctx, const Torques& tau_last) noexcept override {
    if (!entered) {
      entered = true;
      enter_m = *ctx.m;
      enter_ctx = ctx;
      enter_tau = tau_last;
    }
    inner_.enter(ctx, tau_last);
  }
  [[nodiscard]] stride::core::Status step(const ControlContext& ctx, Torques& tau_out) noexcept override {
    const stride::core::Status st = inner_.step(ctx, tau_out);
    if (entered && !stop_requested)
      steps.push_back(Step{*ctx.m, ctx, tau_out, st});  // not RT: a test-rig tool
    return st;
  }
  void request_stop() noexcept override {
    stop_requested = true;
    inner_.request_stop();
  }
  [[nodiscard]] bool stopped() const noexcept override { return inner_.stopped(); }
  void warm(const ControlContext& next) noexcept override { inner_.warm(next); }

  std::vector<Step> steps;
  bool entered = false, stop_requested = false;
  Measurements enter_m{};
  ControlContext enter_ctx{};
  Torques enter_tau{};

 private:
  ModeController& inner_;
};

/// The outcome of replaying a recording through a fresh walk controller.
struct ReplayResult {
  bool ok = false;  ///< the configuration loaded and the tables built
  std::string error;
  std::size_t steps = 0;       ///< steps replayed (all passes)
  std::size_t mismatches = 0;  ///< steps whose torques or status differ from the recording (bitwise)
};

/// Runs one replayed step: run_step() is the step; run_warm() (optional to call,
/// before run_step) is the controller's cache warm-up (ModeController::warm) on
/// the previous step's measurements, as the real-time loop would call it.
using AroundStep = std::function<void(int pass, std::size_t step, const std::function<void()>& run_warm,
                                      const std::function<void()>& run_step)>;

/// Replays `rec` through a fresh CoreWalkController on the embedded tables with
/// gait settings `walk_cfg` (and the estimator and low-level options the run had),
/// `passes` times. `around_step(pass, i, fn)` runs
/// the step (see AroundStep) and may time it; empty: just run the step.
inline ReplayResult replay_walk(const WalkRecorder& rec, const WalkConfig& walk_cfg, int passes,
                                const AroundStep& around_step = {}, const EstimatorConfig& estimator = {},
                                const LowLevelConfig& lowlevel = {}) {
  ReplayResult r;
  auto tables = std::make_unique<CoreTables>();
  load_core_tables(*tables);
  if (!tables->walking_ready) {
    r.error = "the embedded walking tables did not build a coordinator";
    return r;
  }
  r.ok = true;
  for (int pass = 0; pass < passes; ++pass) {
    CoreWalkController walk(&tables->coordinator, walk_cfg, estimator, lowlevel);
    ControlContext ctx = rec.enter_ctx;
    ctx.m = &rec.enter_m;
    walk.enter(ctx, rec.enter_tau);
    for (std::size_t i = 0; i < rec.steps.size(); ++i) {
      const auto& s = rec.steps[i];
      ctx = s.ctx;
      ctx.m = &s.m;
      Torques tau{};
      stride::core::Status st = stride::core::Status::kOk;
      const std::function<void()> one = [&] { st = walk.step(ctx, tau); };
      const std::function<void()> warm = [&] {
        ControlContext prev = i > 0 ? rec.steps[i - 1].ctx : ctx;
        prev.m = i > 0 ? &rec.steps[i - 1].m : ctx.m;
        prev.t_ns = ctx.t_ns;  // the next cycle's time, the last measurements
        walk.warm(prev);
      };
      if (around_step) {
        around_step(pass, i, warm, one);
      } else {
        one();
      }
      ++r.steps;
      if (st != s.status || std::memcmp(tau.data(), s.tau.data(), sizeof(tau)) != 0) ++r.mismatches;
    }
  }
  return r;
}

/// The same with the walk section of the firmware configuration at `config_path`.
inline ReplayResult replay_walk(const WalkRecorder& rec, const std::string& config_path, int passes,
                                const AroundStep& around_step = {}) {
  auto loaded = load_config(config_path);
  if (!loaded.config) {
    ReplayResult r;
    r.error = loaded.error.message();
    return r;
  }
  return replay_walk(rec, loaded.config->walk, passes, around_step, loaded.config->estimator,
                     loaded.config->lowlevel);
}

}  // namespace stride::firmware
