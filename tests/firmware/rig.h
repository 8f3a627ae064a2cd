#pragma once
// The firmware cycle wired to the fake robot over in-process CAN buses, run in
// lockstep in the test thread. Used by the cycle, supervisor-cause and
// allocation tests.
#include <atomic>
#include <cmath>
#include <string>

#include "fake_robot.h"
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
  stride::core::Status step(const stride::firmware::ControlContext&, stride::firmware::Torques& tau) noexcept override {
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
      : cfg(std::move(c)), robot(cfg), stand(cfg, "stand posture-hold adapter"), commands(64) {
    auto buses = robot.firmware_buses();
    if (io.configure(cfg, buses) != stride::core::Status::kOk) std::abort();
    if (io.activate() != stride::core::Status::kOk) std::abort();
    stride::firmware::CycleResources res;
    res.io = &io;
    res.stand = &stand;
    res.walk = &walk;
    res.commands = &commands;
    res.estop = &estop;
    res.status = &status;
    res.log = log;
    res.tables_status = stride::core::Status::kOk;
    if (cycle.configure(cfg, res) != stride::core::Status::kOk) std::abort();
    if (cycle.activate(0) != stride::core::Status::kOk) std::abort();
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
  void command(stride::firmware::CommandKind k, double v = 0.0) {
    stride::firmware::Command c;
    c.kind = k;
    c.value = v;
    (void)commands.push(c);
  }

  stride::firmware::FirmwareConfig cfg;
  FakeRobot robot;
  stride::firmware::CanRobotIo io;
  stride::firmware::PostureHoldAdapter stand;
  ScriptedController walk;
  stride::firmware::SpscRing<stride::firmware::Command> commands;
  std::atomic<bool> estop{false};
  stride::firmware::SeqLock<stride::firmware::StatusSnapshot> status;
  stride::firmware::FirmwareCycle cycle;
  stride::firmware::CycleTiming timing;
  std::int64_t t_ns = 0;
};

}  // namespace stride::test
