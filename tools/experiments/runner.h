#pragma once
/// @file
/// One experiment run: the deployed firmware cycle (stride_firmware_lib: CanRobotIo,
/// FirmwareCycle, supervisor, the mode controllers) against the simulated robot
/// (simhost's SimSession: Simbody world + emulated CAN nodes) in lockstep over the
/// drivers' in-process CAN buses. Every torque goes firmware -> CAN frames -> emulated
/// drive -> Simbody; every measurement comes back the same way. Host tool, not RT code.
///
/// Per control period it records one row of ground truth and firmware state (trace),
/// and at the end a summary (simhost's summary + the firmware's view + stepping
/// metrics). Used by stride-experiment (one run, files) and stride-demo.

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stride/core/policy/coordinator.h"
#include "stride/firmware/assembly.h"
#include "stride/firmware/core_walk.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"

namespace stride::experiments {

/// Which controller the firmware's stand mode uses.
using StandKind = stride::firmware::StandKind;
using stride::firmware::to_string;

/// Called around every firmware cycle (e.g. a test's allocation guard); the
/// simulator's work is outside begin()..end().
class CycleObserver {
 public:
  virtual ~CycleObserver() = default;
  virtual void begin() = 0;
  virtual void end() = 0;
};

struct RunOptions {
  std::string firmware_config;  ///< firmware JSON (bus kinds are replaced by in-process)
  StandKind stand = StandKind::kPolicy;
  int trace_every = 1;                   ///< a trace row every N control periods (0: no trace)
  double foot_moved_threshold_m = 0.02;  ///< a foot that moved more than this = "stepped"
  /// Walk mode's coordinator. Unset: the firmware configuration's "coordinator" section
  /// (what stride-firmware runs with the same file).
  std::optional<stride::core::policy::CoordinatorConfig> coordinator{};
  /// Walk mode's gait state machine. Unset: the firmware configuration's "walk"
  /// section (what stride-firmware runs with the same file).
  std::optional<stride::firmware::WalkConfig> walk{};
  /// Walk mode's step planner; unset: the walk configuration's ("walk.planner").
  std::optional<stride::firmware::WalkPlanner> planner{};
  CycleObserver* observer = nullptr;  ///< optional, around each firmware cycle
  /// Optional: given walk mode's controller, returns the one the cycle uses
  /// (a decorator around it, e.g. to record what it is fed; it must outlive the run).
  std::function<stride::firmware::ModeController*(stride::firmware::ModeController&)> wrap_walk{};
  /// >= 0: end the run this long after the first push started (push sweeps).
  double end_after_push_s = -1.0;
  /// >= 0: keep the coordinator's t_td search (paper Fig. 4: per-sample values of
  /// every subsystem and their sum) of the first single-support walk cycle at
  /// least this long after the first push started (RunResult::fig4).
  double fig4_after_push_s = -1.0;
  /// Non-empty: the simulator's log (ground truth, no bus frames) goes to this
  /// file, for tools/simlog and tools/render.
  std::string sim_log{};
  /// With sim_log: the bus frames too (tools/experiments/plant_signals decodes them).
  bool sim_log_frames = false;
  /// Optional: the embedded tables loaded once by the caller (FirmwareStack::shared_tables;
  /// many runs in one process skip the per-run validation of the blobs); null: each run
  /// loads them with `coordinator`.
  const stride::firmware::CoreTables* tables = nullptr;
};

/// One sample of the coordinator's 1-D search over t_td (CoordinatorOutputs arrays).
struct ValueSample {
  double t_td_s, total, sagittal, coronal, swing_x, swing_y, swing_z;
  double x_td_m, y_td_m;  ///< x_td*(t), y_td*(t): heading frame, world-side, relative to the stance foot
};

/// The walk cycle whose search RunResult::fig4 holds.
struct Fig4Cycle {
  double t_s = -1.0;  ///< simulated time of the cycle (-1: none kept)
  double time_in_phase_s = 0.0;
  int stance = -1;                                        ///< 0 left, 1 right
  double t_decision_s = 0.0, x_td_m = 0.0, y_td_m = 0.0;  ///< the decision taken
  std::vector<ValueSample> samples;
};

/// A gait event of the walk controller (its own phase changes, not contact sensing).
struct WalkEvent {
  double t_s;
  bool touchdown;                ///< true: double support began; false: a lift-off
  int foot;                      ///< the foot that touched down / lifted: 0 left, 1 right
  std::array<double, 3> com_m;   ///< ground truth CoM at the event
  std::array<double, 3> foot_m;  ///< ground truth position of that foot
};

/// One trace row (per control period, after the physics step).
struct TraceRow {
  double t_s;                                ///< simulated time since release from the hoist
  int mode;                                  ///< firmware::Mode
  std::array<double, 3> com_m, vcom_mps;     ///< ground truth, world
  std::array<double, 3> foot_l_m, foot_r_m;  ///< ground truth foot points
  std::array<double, 2> fz_N;                ///< ground normal force per foot
  std::array<int, 2> contact;
  double tilt_rad;
  std::array<double, 3> push_N;
  std::array<double, 3> est_com_m, est_vcom_mps;  ///< the firmware's estimate (core stand only)
  double tau_max_Nm;                              ///< largest |commanded torque|
  // Walk mode only (else -1 / 0): the controller's gait state and decision.
  int walk_phase = -1;                ///< core::policy::Phase (0 single, 1 double support)
  int walk_stance = -1;               ///< 0 left, 1 right
  double t_decision_s = 0.0;          ///< t_td* (single) or t_t* (double support)
  double x_td_m = 0.0, y_td_m = 0.0;  ///< touchdown place, heading frame, relative to the stance foot
  int walk_steps = 0;                 ///< touchdowns since walk mode was entered
  int sagittal_index = -1;
  double yaw_rad = 0.0;               ///< torso yaw, ground truth
  std::array<double, 8> q_leg_rad{};  ///< ground truth leg joints: l hip x y z, l knee, r hip x y z, r knee
  double roll_rad = 0.0, pitch_rad = 0.0;  ///< torso roll / pitch, ground truth (ZYX Euler)
  // Walk mode only: the coordinator's LIPM controls and the low level's flags.
  double tau_x_Nm = 0.0, tau_y_Nm = 0.0;  ///< coronal / sagittal control, world-side
  int ll_flags = 0;                       ///< 1 torque saturated, 2 force infeasible, 4 yaw slip risk
  int deferred_liftoffs = 0;              ///< WalkTelemetry::deferred_liftoffs
  std::array<double, 2> vfoot_l_mps{}, vfoot_r_mps{};  ///< ground truth foot point velocity, x y
  std::array<double, 3> omega_T_radps{};  ///< ground truth torso angular velocity (gyro), torso frame
  // Walk mode only: the low level's planned contact forces (Ground, N), left then right.
  std::array<double, 2> plan_fy_N{}, plan_fz_N{};
  std::array<double, 2> f_des_N{},
      n_des_Nm{};      ///< the low level's desired total force / moment about the CoM (x y)
  int ll_contact = 0;  ///< planned contact set: 1 left, 2 right, +4 left held, +8 right held
  // Rigid feet (0 with point feet): ankle drives [l roll, l pitch, r roll, r pitch].
  std::array<double, 4> ankle_q_rad{}, ankle_u_radps{};  ///< ground truth, drive sense
  std::array<double, 4> ankle_tau_cmd_Nm{};              ///< the firmware's command (tau_cmd[8..11])
  std::array<double, 4> ankle_tau_applied_Nm{};          ///< what the servo applies (tau_applied[8..11])
  std::array<double, 4> foot_tau_W_Nm{};  ///< ground moment on each foot, x y, left then right (truth)
  std::array<int, 2> corners{};           ///< rigid sole corners touching, left / right
  std::array<double, 4> plan_tau_Nm{};    ///< walk: planned foot torques x y, left then right
};

struct RunResult {
  simhost::Summary sim;
  std::string sim_json;          ///< SimSession::summary_json()
  std::string stand_controller;  ///< name() of the stand controller
  std::string walk_controller;
  std::string walk_planner;  ///< "ics" or "dcm": the planner that ran
  bool stand_is_adapter = true;
  bool walk_is_adapter = true;
  std::string final_mode;
  bool tripped = false;
  std::string trip_reason;
  double trip_t_s = -1.0;  ///< simulated time of the supervisor's trip (-1: none)
  double controlled_stop_t_s =
      -1.0;  ///< simulated time the supervisor first asked for a controlled stop (-1: never)
  std::string controlled_stop_reason;  ///< its cause, as trip_reason ("": none)
  double first_stand_s = -1.0;         ///< session clock (hoist included) when the firmware entered stand
  std::string preflight_last;          ///< the last reason preflight refused (while in preflight)
  double hoist_s = 0.0;                ///< session clock at release from the hoist
  std::vector<std::pair<double, std::string>> mode_changes;  ///< (session clock, firmware mode)
  bool stepped = false;          ///< a foot lost contact or moved > threshold after the first push
  double max_foot_move_m = 0.0;  ///< after release
  bool recovered = false;        ///< !fell && !tripped && at the end |vcom| < 0.1 m/s
  std::array<double, 2> final_vcom_mps{};
  std::vector<TraceRow> trace;
  double wall_s = 0.0;
  double first_push_s = -1.0;          ///< simulated time the first push started (-1: none)
  double t_end_s = 0.0;                ///< simulated time at the end of the run
  std::vector<WalkEvent> walk_events;  ///< lift-offs and touchdowns in walk mode
  Fig4Cycle fig4;                      ///< see RunOptions::fig4_after_push_s
};

/// Runs `scenario` to its end. On a set-up error returns false and sets *error.
bool run(const simhost::Scenario& scenario, const RunOptions& opt, RunResult* out, std::string* error);

/// Writes trace.csv, summary.json (and fig4.csv when a search was kept) into `dir` (created). Returns false
/// on I/O error.
bool write_outputs(const std::string& dir, const simhost::Scenario& scenario, const RunOptions& opt,
                   const RunResult& r, std::string* error);

/// The summary as JSON text (what summary.json holds).
std::string summary_json(const simhost::Scenario& scenario, const RunOptions& opt, const RunResult& r);

}  // namespace stride::experiments
