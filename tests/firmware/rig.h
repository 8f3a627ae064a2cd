#pragma once
// The firmware stack (assembly.h) over the fake robot on in-process CAN buses,
// run in lockstep in the test thread: stand mode holds the posture (joint PD),
// walk mode is a controller under the test's control. Used by the cycle,
// supervisor-cause and lockstep tests.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "fake_robot.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/can_robot_io.h"
#include "stride/firmware/config.h"
#include "stride/firmware/controllers.h"
#include "stride/firmware/cycle.h"

namespace stride::test {

inline stride::firmware::FirmwareConfig default_config() {
  auto r = stride::firmware::load_config(STRIDE_FW_DEFAULT_CONFIG);
  if (!r.config) std::abort();
  return *r.config;
}

/// A controller under the test's control (e.g. to emit NaN).
class ScriptedController final : public stride::firmware::ModeController {
 public:
  const char* name() const noexcept override { return "scripted (test)"; }
  bool is_adapter() const noexcept override { return true; }
  void enter(const stride::firmware::ControlContext&, const stride::firmware::Torques&) noexcept override {}
  stride::core::Status step(const stride::firmware::ControlContext&,
                            stride::firmware::Torques& tau) noexcept override {
    tau = out;
    return status;
  }
  void request_stop() noexcept override { stop_requested = true; }
  bool stopped() const noexcept override { return stop_done; }
  stride::firmware::Torques out{};
  stride::core::Status status = stride::core::Status::kOk;
  bool stop_requested = false;
  bool stop_done = true;  ///< what stopped() answers (true: a stop completes at once)
};

struct Rig {
  explicit Rig(stride::firmware::FirmwareConfig c = default_config(), stride::firmware::Logger* log = nullptr)
      : cfg(std::move(c)), robot(cfg), stack(make_stack(cfg, robot, walk, log)) {
    robot.step();  // NMT + configs
  }
  /// One lockstep cycle: the firmware reads what the robot answered, computes, writes; the robot answers.
  void run(int n = 1) {
    for (int i = 0; i < n; ++i) {
      cycle.cycle(t_ns, timing);
      robot.step();
      t_ns += cfg.period_ns;
    }
  }
  /// Runs until mode m (at most max cycles); true if reached.
  bool run_until(stride::firmware::Mode m, int max = 2000) {
    for (int i = 0; i < max; ++i) {
      if (cycle.mode() == m) return true;
      run();
    }
    return cycle.mode() == m;
  }
  void command(stride::firmware::CommandKind k, double v = 0.0) { (void)stack->command(k, v); }

  stride::firmware::FirmwareConfig cfg;
  FakeRobot robot;
  ScriptedController walk;
  std::unique_ptr<stride::firmware::FirmwareStack> stack;
  stride::firmware::CanRobotIo& io = stack->io();
  stride::firmware::ModeController& stand = stack->stand();
  stride::firmware::SpscRing<stride::firmware::Command>& commands = stack->commands();
  std::atomic<bool>& estop = stack->estop();
  stride::firmware::SeqLock<stride::firmware::StatusSnapshot>& status = stack->status();
  stride::firmware::FirmwareCycle& cycle = stack->cycle();
  stride::firmware::CycleTiming timing;
  std::int64_t t_ns = 0;

 private:
  static std::unique_ptr<stride::firmware::FirmwareStack> make_stack(
      const stride::firmware::FirmwareConfig& cfg, FakeRobot& robot, ScriptedController& walk,
      stride::firmware::Logger* log) {
    auto s = std::make_unique<stride::firmware::FirmwareStack>();
    stride::firmware::StackOptions opt;
    opt.stand = stride::firmware::StandKind::kPosture;
    opt.tables = &stride::firmware::FirmwareStack::shared_tables();
    opt.wrap_walk = [&walk](stride::firmware::ModeController&) { return &walk; };
    opt.log = log;
    if (s->configure(cfg, robot.firmware_buses(), opt) != stride::core::Status::kOk ||
        s->activate(0) != stride::core::Status::kOk) {
      std::fprintf(stderr, "rig: %s\n", s->error().c_str());
      std::abort();
    }
    return s;
  }
};

}  // namespace stride::test
