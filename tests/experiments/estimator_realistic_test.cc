// The state estimator against the simulator's ground truth while the firmware walks on
// the realistic plant (simhost/plants/realistic.json: noisy, biased, quantised sensors,
// a lagging torque servo, body errors, rigid feet): the RMS over the walk of the world
// frame CoM velocity error, from the runner's trace (truth and the walk controller's
// estimate, every control period), up to kBeforeEnd_s before a trip or fall if the walk
// has one (whether it walks on is the campaigns' question; the test asks for at least
// kMinJudged_s of walking judged). The shipped estimator stays under a bound; the same
// estimator with its joint-velocity filter on and mistuned (half the default process noise:
// the filtered velocities lag) goes above it while still walking, so the bound is one the
// test can fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "runner.h"

namespace ex = stride::experiments;
namespace sh = stride::simhost;

namespace {

constexpr double kVdes_mps = 0.5;
constexpr double kDuration_s = 12.0;
constexpr double kFromWalk_s = 1.0;   ///< skip the first second of walking (the start transient)
constexpr double kBeforeEnd_s = 0.5;  ///< stop judging this long before a trip or fall
constexpr double kMinJudged_s = 5.0;  ///< walking judged at least this long
/// RMS CoM velocity error bound, m/s (when written: the shipped estimator 0.069, the
/// mistuned filter 0.143).
constexpr double kRmsBound_mps = 0.10;

// walk_from_rest.json at kVdes_mps on the realistic plant, seeded.
sh::Scenario realistic_walk() {
  sh::Scenario sc;
  std::string err;
  EXPECT_TRUE(sh::load_scenario(
      std::string(STRIDE_SOURCE_DIR) + "/tools/experiments/scenarios/walk_from_rest.json", sc, &err))
      << err;
  EXPECT_TRUE(sh::load_plant("realistic", sc.plant, &err)) << err;
  sc.duration_s = kDuration_s;
  sc.seed = 7;
  for (auto& c : sc.commands)
    if (c.kind == sh::CommandSpec::Kind::kVdes) c.v_des_mps = kVdes_mps;
  return sc;
}

// The shipped configuration (its low level is the rigid-feet one: firmware/README.md) with
// `estimator_json` as its estimator section (empty: the shipped estimator), written to the
// test's temporary directory.
std::string config_for(const std::string& name, const std::string& estimator_json) {
  std::ifstream in(STRIDE_FW_DEFAULT_CONFIG);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "\"format_version\": 1,";
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  const std::string sections = estimator_json.empty() ? "" : " \"estimator\": " + estimator_json + ",";
  text.replace(at, key.size(), key + sections);
  const std::string path = ::testing::TempDir() + "estimator_realistic_test_" + name + ".json";
  std::ofstream(path) << text;
  return path;
}

struct Result {
  double rms_mps = NAN;
  int rows = 0;
  bool fell = false, tripped = false;
  std::string why;
};

Result walk_rms(const std::string& config, const char* label) {
  ex::RunOptions o;
  o.firmware_config = config;
  o.stand = ex::StandKind::kPolicy;
  o.trace_every = 1;
  ex::RunResult r;
  std::string err;
  EXPECT_TRUE(ex::run(realistic_walk(), o, &r, &err)) << err;
  double t_walk = -1.0, sum = 0.0;
  Result out;
  out.fell = r.sim.fell;
  out.tripped = r.tripped;
  out.why = r.sim.fall_reason + " " + r.trip_reason;
  double t_end = INFINITY;
  if (r.tripped && r.trip_t_s >= 0.0) t_end = r.trip_t_s - kBeforeEnd_s;
  if (r.sim.fell && r.sim.fall_time_s >= 0.0) t_end = std::min(t_end, r.sim.fall_time_s - kBeforeEnd_s);
  for (const ex::TraceRow& row : r.trace) {
    if (row.walk_phase < 0) continue;  // the estimate in the trace is the walk controller's
    if (t_walk < 0.0) t_walk = row.t_s;
    if (row.t_s < t_walk + kFromWalk_s || row.t_s >= t_end) continue;
    double e2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double e =
          row.est_vcom_mps[static_cast<std::size_t>(i)] - row.vcom_mps[static_cast<std::size_t>(i)];
      e2 += e * e;
    }
    sum += e2;
    ++out.rows;
  }
  if (out.rows > 0) out.rms_mps = std::sqrt(sum / out.rows);
  std::printf("%s: RMS CoM velocity error %.4f m/s over %d cycles (bound %.3f)\n", label, out.rms_mps,
              out.rows, kRmsBound_mps);
  return out;
}

}  // namespace

TEST(EstimatorRealistic, CoMVelocityErrorWhileWalking) {
  const Result shipped = walk_rms(config_for("shipped", ""), "shipped estimator");
  if (shipped.fell || shipped.tripped)
    std::printf("judged up to %.1f s before: %s\n", kBeforeEnd_s, shipped.why.c_str());
  EXPECT_GE(shipped.rows, static_cast<int>(kMinJudged_s * 400.0));  // 400 Hz
  EXPECT_LT(shipped.rms_mps, kRmsBound_mps);
}

TEST(EstimatorRealistic, AMistunedVelocityFilterExceedsTheBound) {
  const std::string degraded =
      config_for("laggy", R"({"filter_joint_vel": true, "joint_acc_sigma_radps2": 4.0})");
  const Result r = walk_rms(degraded, "mistuned joint-velocity filter");
  EXPECT_GT(r.rows, 0);
  EXPECT_GT(r.rms_mps, kRmsBound_mps);
}
