#pragma once
/// @file
/// SimSession: one simulator run - the World, the emulated nodes on the given buses
/// (each wrapped in a FaultyBus), the scenario's pushes and faults, the hoist hold at
/// start, fall detection, gait events, the log and the JSON summary. The timing
/// modes drive it:
///   lockstep:  for each SYNC period the master sends: session.poll(); session.advance_period();
///   real time: loop { session.poll(); session.advance_to(wall-clock sim time); }
/// (stride-sim and tools/sim's run_lockstep_in_process() are the two drivers). Not RT code.
///
/// Log format (binary, little-endian; simhost/README.md, reader tools/simlog):
///   header: "SSIMLOG1" (8 bytes), u32 version = 1, u32 n_fields, u32 json_len,
///           json_len bytes of JSON metadata {"fields": [...names...], "scenario": ...,
///           "step_s": ..., "bus_names": [...]}
///   records, each starting with a u8 type:
///     1 truth: n_fields f64 (one per control period; fields named in the header)
///     2 frame: f64 t_s, u8 bus, u8 dir (0 = master -> nodes, 1 = nodes -> master),
///              u32 can id, u8 len, u8 flags, len data bytes

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "stride/drivers/bus_map.h"
#include "stride/simhost/fault_bus.h"
#include "stride/simhost/nodes.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/world.h"

namespace stride::simhost {

struct SessionOptions {
  std::string log_path;       ///< empty: no log
  bool log_frames = true;     ///< bus traffic in the log
  int log_every_periods = 1;  ///< truth record decimation
  /// Send the nodes' boot-up heartbeats at the first poll() instead of at construction
  /// (a lockstep simulator process: the boot-ups then reach a master that attached
  /// after the simulator started, in a fixed place of the log, whatever the start order).
  bool defer_boot = false;
};

/// A push as applied (for the summary).
struct AppliedPush {
  double t_start_s = 0.0, duration_s = 0.0;
  std::array<double, 3> force_W_N{};
  std::string trigger;  ///< "t=2.0" or "0.2 s after left_liftoff #5"
};

/// A gait event seen in the ground truth.
struct GaitEventRecord {
  GaitEvent event;
  double t_s;
};

struct Summary {
  std::string scenario;
  double duration_s = 0.0;  ///< simulated time run (after the hoist)
  double hold_s = 0.0;      ///< control periods spent on the hoist
  bool fell = false;
  double fall_time_s = -1.0;
  std::string fall_reason;    ///< "torso CoM below 0.6 m" / "torso tilt over 45 deg"
  double distance_m = 0.0;    ///< CoM displacement in the ground plane, start to end
  double distance_x_m = 0.0;  ///< ... along x
  std::array<double, 2> speed_window_s{};
  double mean_speed_mps = 0.0;  ///< CoM x displacement over the window / window length
  int step_count = 0;           ///< touchdowns (either foot) after the first lift-off
  std::vector<AppliedPush> pushes;
  std::uint64_t frames_rx = 0, frames_tx = 0, emcy = 0, syncs = 0;
  std::uint64_t frames_lost = 0, frames_corrupted = 0;  ///< by the scenario's bus faults (all buses)
  std::uint64_t frames_retransmitted = 0;  ///< CRC errors (error frame + retransmission), all buses
  std::int64_t sim_steps = 0;
  double wall_s = 0.0;
  double real_time_factor = 0.0;      ///< simulated / wall time
  double cpu_s = 0.0;                 ///< CPU time of the calling thread over the run
  double real_time_factor_cpu = 0.0;  ///< simulated / CPU time (what a free core would give)
};

class SimSession {
 public:
  /// `raw_buses[b]` is bus b of `map` (the simulator's endpoints). Not RT.
  SimSession(const Scenario& scenario, const drivers::BusMap& map,
             std::span<drivers::CanBus* const> raw_buses, const SessionOptions& options = {});
  ~SimSession();

  /// Handles all pending frames (see NodeEmulator::poll). Returns the SYNC periods seen.
  int poll();
  /// Advances one control period (or, on the hoist, only counts it).
  void advance_period();
  /// Real time: advances to wall time t_wall_s since the start (whole steps, not beyond
  /// the duration); while on the hoist the world waits and its time origin moves.
  void advance_to(double t_wall_s);
  /// True when the duration is reached or the robot fell stop_after_fall_s ago.
  [[nodiscard]] bool finished() const;
  /// Time of the fault/delay clock: simulated time plus time spent on the hoist.
  [[nodiscard]] double clock_s() const { return clock_s_; }
  /// The operator commands that fell due since the last call (for an in-process controller).
  std::vector<CommandSpec> take_due_commands();

  [[nodiscard]] Summary summary() const;
  /// The summary as JSON text.
  [[nodiscard]] std::string summary_json() const;
  void set_wall_time(double wall_s, double cpu_s = 0.0) {
    wall_s_ = wall_s;
    cpu_s_ = cpu_s;
  }
  /// Flushes and closes the log.
  void close_log();

  [[nodiscard]] World& world() { return *world_; }
  [[nodiscard]] NodeEmulator& nodes() { return *nodes_; }
  [[nodiscard]] bool released() const { return released_; }
  [[nodiscard]] const std::vector<GaitEventRecord>& gait_events() const { return events_; }
  [[nodiscard]] FaultyBus& bus(int b) { return *fbus_[b]; }

 private:
  void before_steps();  // schedule pushes and faults at the current time
  void after_period();  // gait events, fall, log
  void log_truth();
  void log_frame(const FrameEvent& e);
  void update_bus_faults();

  Scenario sc_;
  drivers::BusMap map_;
  SessionOptions opt_;
  std::unique_ptr<World> world_;
  std::vector<std::unique_ptr<FaultyBus>> fbus_;
  std::vector<drivers::CanBus*> fbus_ptrs_;
  std::unique_ptr<NodeEmulator> nodes_;
  std::FILE* log_ = nullptr;
  std::vector<double> rec_;
  bool released_ = false;
  bool booted_ = false;
  double clock_s_ = 0.0;
  double hold_s_ = 0.0;
  std::size_t next_command_ = 0;
  std::vector<CommandSpec> commands_sorted_;
  // pushes: resolved start times (NaN until the triggering event happened)
  std::vector<double> push_start_s_;
  std::vector<AppliedPush> applied_;
  std::vector<bool> push_logged_;
  std::vector<GaitEventRecord> events_;
  std::array<bool, 2> contact_{true, true};
  bool lifted_once_ = false;
  int steps_count_ = 0;
  bool fell_ = false;
  double fall_t_ = -1.0;
  std::string fall_reason_;
  std::array<double, 2> com_xy0_{};
  std::vector<std::pair<double, double>> com_x_track_;  // (t, com x) per period
  std::uint64_t frames_rx_ = 0, frames_tx_ = 0;
  long periods_ = 0;
  double wall_s_ = 0.0;
  double cpu_s_ = 0.0;
};

/// CPU time of the calling thread [s] (CLOCK_THREAD_CPUTIME_ID).
double thread_cpu_seconds();

}  // namespace stride::simhost
