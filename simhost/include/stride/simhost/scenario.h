#pragma once
/// @file
/// Scenario files (JSON; format in simhost/README.md): initial state, operator
/// commands over time, pushes (at a time or at a gait phase), node and bus faults,
/// duration and the summary window. A malformed file gives one error message that
/// names the line and the field ("scenario.json:12: /pushes/0/force_N: expected an
/// array of 3 numbers"). Not RT code (strings, heap).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "stride/simhost/fault_bus.h"
#include "stride/simhost/nodes.h"
#include "stride/simhost/plant.h"

namespace stride::simhost {

/// Gait events the push scheduler can trigger on (from ground-truth contact).
enum class GaitEvent : std::uint8_t { kLeftLiftoff = 0, kRightLiftoff, kLeftTouchdown, kRightTouchdown };
[[nodiscard]] const char* to_string(GaitEvent e);

struct PushSpec {
  bool at_phase = false;  ///< false: at t_s; true: delay_s after the n-th event
  double t_s = 0.0;
  GaitEvent event = GaitEvent::kLeftLiftoff;
  int occurrence = 1;  ///< 1 = the first such event
  double delay_s = 0.0;
  double duration_s = 0.1;
  std::array<double, 3> force_W_N{};  ///< on the torso CoM, Ground frame
};

struct CommandSpec {
  enum class Kind : std::uint8_t { kStart = 0, kStop, kVdes };
  double t_s = 0.0;
  Kind kind = Kind::kStart;
  double v_des_mps = 0.0;  ///< kVdes
};

struct FaultSpec {
  enum class Kind : std::uint8_t { kNode = 0, kBus };
  Kind kind = Kind::kNode;
  double t_s = 0.0;
  double duration_s = 1e30;
  NodeFault node{};        ///< kNode (its t_start_s / duration_s are set from the spec)
  int bus = 0;             ///< kBus: bus index (-1 = every bus)
  BusFaults bus_faults{};  ///< kBus
};

struct InitialSpec {
  double knee_rad = 0.3;
  std::array<double, 2> p_xy_m{0.0, 0.0};        ///< torso origin over the ground
  std::array<double, 3> v_W_mps{0.0, 0.0, 0.0};  ///< initial whole-body velocity
  bool hold_until_torque = true;                 ///< hang on a hoist until every leg drive is in kTorque
  double hold_max_s = 5.0;                       ///< ... but at most this long (control periods)
};

struct Scenario {
  std::string name = "unnamed";
  double duration_s = 10.0;
  double step_s = 0.5e-3;
  std::uint64_t seed = 1;
  double actuator_lag_s = 0.0;
  InitialSpec initial{};
  std::vector<CommandSpec> commands;
  std::vector<PushSpec> pushes;
  std::vector<FaultSpec> faults;
  std::array<double, 2> speed_window_s{-1.0, -1.0};  ///< mean speed window; <0: last half
  double stop_after_fall_s = 0.5;                    ///< end the run this long after a fall
  /// What the simulated robot is (plant.h; absent: the ideal plant). `--plant` replaces it.
  Plant plant{};
};

/// Parses scenario JSON. `origin` names the source in messages. On error returns false
/// and sets *error to "<origin>:<line>: <json pointer>: <what>".
bool parse_scenario(const std::string& text, const std::string& origin, Scenario& out, std::string* error);
/// Reads and parses a file.
bool load_scenario(const std::string& path, Scenario& out, std::string* error);

/// Line (1-based) of byte offset `offset` in `text`.
int line_of_offset(const std::string& text, std::size_t offset);

}  // namespace stride::simhost
