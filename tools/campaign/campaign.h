#pragma once
/// @file
/// Campaigns: many randomised, seeded episodes of the real firmware cycle against the
/// simulated robot (tools/experiments/runner.h), and the statistics over them.
///
/// A campaign file (JSON, format in tools/campaign/README.md) is a base scenario, the
/// firmware settings and distributions of factors. Episode k of seed S is generated from
/// (S, k) alone: every random value is a counter-based draw splitmix64(S, k, factor id),
/// the factor id being a hash of the distribution's JSON pointer in the campaign file, so
/// any episode can be re-run alone and adding a factor leaves the other draws as they were.
/// Host tool, not RT code (strings, heap, exceptions inside the parser only).

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "stride/simhost/scenario.h"

namespace stride::experiments {
struct RunResult;
}
namespace stride::firmware {
struct CoreTables;
}

namespace stride::campaign {

// ---- counter-based random draws ----

/// Sebastiano Vigna's splitmix64 finaliser (a bijection of 64-bit words).
[[nodiscard]] std::uint64_t splitmix64(std::uint64_t x);
/// 64-bit FNV-1a hash of a string (the factor id of a JSON pointer).
[[nodiscard]] std::uint64_t factor_id(std::string_view pointer);
/// A 64-bit word from (seed, episode, factor, k): k numbers several draws of one factor.
[[nodiscard]] std::uint64_t draw_bits(std::uint64_t seed, std::uint64_t episode, std::uint64_t factor,
                                      std::uint64_t k = 0);
/// Uniform in [0, 1) (53 bits) from the same counters.
[[nodiscard]] double draw_u01(std::uint64_t seed, std::uint64_t episode, std::uint64_t factor,
                              std::uint64_t k = 0);

// ---- statistics ----

struct Interval {
  double lo = 0.0, hi = 0.0;
};
/// Wilson score interval of k successes in n trials at normal quantile z (1.96: 95 %).
/// n = 0 gives [0, 1].
[[nodiscard]] Interval wilson(long k, long n, double z = 1.959963984540054);

// ---- the campaign file ----

/// A random factor: one distribution in the campaign file.
struct Factor {
  enum class Kind { kUniform, kIntUniform, kChoice, kGaitCycle };
  std::string pointer;  ///< where it is in the campaign file ("/pushes/0/impulse_Ns")
  std::string column;   ///< its episodes.csv column ("pushes.0.impulse_Ns")
  Kind kind = Kind::kUniform;
  double lo = 0.0, hi = 1.0;            ///< kUniform, kIntUniform, kGaitCycle (fractions of a gait period)
  std::vector<nlohmann::json> choices;  ///< kChoice
  std::vector<std::string> labels;      ///< kChoice: the csv value of each choice
  int bins = 5;                         ///< kUniform: equal bins for the summary
  bool distinct_from_previous = false;  ///< kChoice of a speed change: never the speed before it
  double periodic = 0.0;                ///< > 0: the value is an angle of this period (e.g. 360)
};

/// What counts as a success (the campaign file's "success"; the default: walking).
struct SuccessRule {
  enum class Kind { kWalking, kNoFall };
  Kind kind = Kind::kWalking;
  /// kWalking only, > 0: the mean CoM speed over the speed window must be at least this.
  double min_speed_mps = 0.0;
  /// Per plant profile (ideal, realistic, ...): replaces min_speed_mps on that plant.
  std::map<std::string, double> min_speed_by_plant_mps;
  /// The minimum speed on `plant` (0: none).
  [[nodiscard]] double min_speed_on(const std::string& plant) const {
    const auto it = min_speed_by_plant_mps.find(plant);
    return it != min_speed_by_plant_mps.end() ? it->second : min_speed_mps;
  }
};
/// The rule's name in summaries ("walking", "no_fall").
[[nodiscard]] const char* to_string(SuccessRule::Kind k);
/// The rule in words, for summary.json and the tables.
[[nodiscard]] std::string describe(const SuccessRule& r);

struct Campaign {
  std::string name;
  std::string path;  ///< the campaign file as given
  std::string dir;   ///< its folder (relative paths in it are relative to this)
  std::uint64_t tune_seed = 0, report_seed = 0;
  int episodes = 100;             ///< default episode count
  nlohmann::json base;            ///< the base scenario (simhost scenario JSON object)
  std::string firmware_config;    ///< resolved path
  nlohmann::json firmware_patch;  ///< RFC 7386 merge patch onto that configuration (null: none)
  std::string stand = "policy";   ///< runner StandKind: policy, core-pd, posture
  /// Walk mode's step planner, "ics" or "dcm" (stride-campaign --planner; "" = the
  /// firmware configuration's walk.planner, which the tool fills in before a run).
  std::string planner;
  nlohmann::json spec;                              ///< the campaign document itself (generation walks it)
  std::vector<Factor> factors;                      ///< every distribution, in file order
  std::map<std::string, std::size_t> factor_index;  ///< pointer -> index in factors
  std::vector<std::pair<double, double>> gait_period_s;  ///< (v_des, gait period) table
  std::string plant_override;                            ///< --plant NAME|FILE (replaces the plant profile)
  SuccessRule success;                                   ///< the file's "success" (default: walking)
};

/// Reads, checks and resolves a campaign file. Unknown keys, wrong types and bad ranges
/// are refused: *error = "<file>:<line>: <json pointer>: <what>". `default_firmware`
/// is the firmware configuration used when the file names none.
bool load_campaign(const std::string& path, const std::string& default_firmware, Campaign& out,
                   std::string* error);
/// The same from text (`origin` names it in messages; `dir` resolves relative paths).
bool parse_campaign(const std::string& text, const std::string& origin, const std::string& dir,
                    const std::string& default_firmware, Campaign& out, std::string* error);

// ---- episodes ----

/// One episode as drawn: its scenario and the factors' values.
struct Episode {
  long index = 0;
  std::uint64_t scenario_seed = 0;            ///< the scenario's "seed" (bus faults, plant noise)
  nlohmann::json scenario;                    ///< the generated scenario JSON
  std::map<std::string, std::string> values;  ///< csv column -> drawn value as written (fixed format)
  std::map<std::string, double> numeric;      ///< csv column -> drawn value (numeric factors)
  std::vector<double> v_des_mps;              ///< commanded speeds in order (the first at the start)
  std::vector<double> switch_t_s;             ///< the instant of each change (v_des_mps[i+1])
  double v_final_mps = 0.0;                   ///< the speed commanded last
  std::string plant;                          ///< plant profile ("ideal" when no plant key is emitted)
  /// Generated array items and the campaign template they came from ("/faults/0" ->
  /// "/faults/0/choice/2"): messages about a generated scenario name the campaign field.
  std::vector<std::pair<std::string, std::string>> origins;
};

/// Generates episode `index` of `seed`. On a campaign the scenario parser refuses,
/// returns false and sets *error (naming the campaign pointer when it can).
bool generate(const Campaign& c, std::uint64_t seed, long index, Episode& out, std::string* error);
/// The generated scenario parsed (simhost::parse_scenario on ep.scenario).
bool episode_scenario(const Campaign& c, const Episode& ep, simhost::Scenario& out, std::string* error);
/// The firmware configuration the episodes run with: c.firmware_config, or (when the
/// campaign patches it) the patched document written to `scratch_path`.
bool firmware_config_path(const Campaign& c, const std::string& scratch_path, std::string& path,
                          std::string* error);
/// The embedded tables built with the firmware configuration at `path`: its coordinator
/// and standing sections, as the firmware itself builds them (FirmwareStack::configure).
/// Loaded once per campaign and shared by its episodes. nullptr and *error when the
/// configuration is refused.
std::unique_ptr<firmware::CoreTables> campaign_tables(const std::string& path, std::string* error);

/// The outcome classes (episodes.csv's `class` column):
///   walking         no fall, no trip, in walk mode at the end;
///   standing        no fall, no trip, in stand mode at the end (a controlled stop, or asked to stop);
///   not_walking     no fall, no trip, in another mode at the end (never started: boot, preflight);
///   safe_stop_fell  the supervisor tripped (safe stop), then the robot fell;
///   safe_stop_up    tripped, and still up at the end, at least kSafeStopSeen_s after the trip;
///   safe_stop       tripped, and the run ended sooner than that after it (whether it falls is not told);
///   fell            fell with no trip before the fall (a trip while falling is in the cause);
///   crashed, error  the worker died, or the episode could not run.
inline constexpr double kSafeStopSeen_s = 1.0;

/// What one episode gave (measured from the run).
struct Outcome {
  long index = 0;
  std::string outcome;        ///< survived, fell, tripped, stopped (not walking at the end), crashed, error
  std::string cls;            ///< the outcome class (above)
  bool success = false;       ///< under the campaign's rule (succeeded())
  std::string cause;          ///< fall reason, trip reason, controlled-stop reason, final mode, ...
  double trip_time_s = -1.0;  ///< the supervisor's trip (-1: none)
  double fall_time_s = -1.0;
  double t_end_s = 0.0;
  double mean_speed_mps = 0.0;   ///< over the speed window (simhost)
  double speed_error_mps = 0.0;  ///< mean_speed - the last v_des (survived only; else NaN)
  double max_com_dev_y_m = 0.0;  ///< largest lateral CoM excursion from its place at release (to the fall)
  double push_t_s = -1.0;        ///< the first push's start (-1: none)
  double push_phase = -1.0;      ///< its place in the gait cycle [0, 1) from the left lift-off (-1: unknown)
  std::string push_support;      ///< l / r (single support on that foot), ds, or empty
  std::vector<double> switch_phase;  ///< each speed change's place in the gait cycle (-1: unknown)
  int steps = 0;                     ///< touchdowns (simhost)
};

/// The trace decimation the campaign runs with (a row every N periods, for the CoM metric).
inline constexpr int kTraceEvery = 4;

/// Whether an instant came while the robot was up (before its fall and the run's end).
bool reached(const Outcome& o, double t_s);
/// Measures the outcome of a finished run of `ep`.
Outcome measure(const Episode& ep, const experiments::RunResult& r);
/// Whether an outcome is a success under the campaign's rule: kWalking: class walking (and, with a
/// minimum speed, a mean speed over the speed window at least that on the episode's plant);
/// kNoFall: class walking or standing (a safe stop ends in torque-off: never a success).
bool succeeded(const Campaign& c, const Episode& ep, const Outcome& o);
/// The outcome classes in the order summaries list them.
const std::vector<std::string>& outcome_classes();
/// An outcome as one line of text and back (exact doubles: workers send them to the parent).
std::string outcome_to_line(const Outcome& o);
bool outcome_from_line(const std::string& line, Outcome& o);

// ---- outputs ----

/// episodes.csv text: a header and one row per episode, in index order. Fixed float
/// formats, no timings: the same campaign gives the same bytes however it was run.
std::string episodes_csv(const Campaign& c, const std::vector<Episode>& eps,
                         const std::vector<Outcome>& outs);

struct RunInfo {
  std::uint64_t seed = 0;
  std::string seed_kind;  ///< tune, report or explicit
  int jobs = 1, ranks = 1;
  double wall_s = 0.0;
  std::string out_dir;
  std::string reproduce_prefix;  ///< "build/bin/stride-campaign tools/campaigns/push.json" (+ --plant ...)
  bool mpi_built = false;
};
/// summary.json: the success rate and its 95 % Wilson interval, rates by factor bin,
/// failures grouped by cause, and a command that reproduces each failure alone.
nlohmann::json summary(const Campaign& c, const std::vector<Episode>& eps, const std::vector<Outcome>& outs,
                       const RunInfo& info);

/// The place of `t_s` in the gait cycle of the left lift-offs `liftoffs_s` (sorted): in
/// [0, 1), or -1 when no cycle brackets it (and none precedes it to extrapolate from).
double gait_phase(const std::vector<double>& liftoffs_s, double t_s);
/// The gait period at `v_mps` from the campaign's table (linear between entries).
double gait_period_at(const Campaign& c, double v_mps);

}  // namespace stride::campaign
