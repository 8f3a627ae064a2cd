// The coordinator's outputs, bit for bit, against a recorded golden file: a
// deterministic set of random inputs on the embedded tables (every sagittal
// set, both phases, both stance sides), under both search strategies, with and
// without the prefetch and the reach bound, plus the refinement variants. Any
// change to the coordinator that alters one output bit fails here; a change
// meant to alter behaviour re-records the file (STRIDE_GOLDEN_WRITE=1) in its
// own commit.
#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/tables/blobs.h"

#ifndef STRIDE_POLICY_GOLDEN_PATH
#error "STRIDE_POLICY_GOLDEN_PATH must name the golden file"
#endif

namespace {
using namespace stride::core;
using namespace stride::core::policy;

constexpr int kStatesPerGroup = 16;

// FNV-1a over the bit patterns of the outputs (field by field: no padding bytes).
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  template <typename T>
  void put(const T& v) {
    bytes(&v, sizeof v);
  }
};

void hash_outputs(const CoordinatorOutputs& o, Hash& h) {
  h.put(static_cast<int>(o.status));
  h.put(static_cast<int>(o.phase));
  for (double v : o.cddot_des_mps2) h.put(v);
  for (double v : o.pddot_swing_des_mps2) h.put(v);
  h.put(o.tau_x_Nm);
  h.put(o.tau_y_Nm);
  h.put(o.t_decision_s);
  h.put(o.x_td_m);
  h.put(o.y_td_m);
  h.put(static_cast<int>(o.transition_due));
  h.put(static_cast<int>(o.terminal_swing));
  h.put(static_cast<int>(o.out_of_range));
  h.put(o.values.sagittal);
  h.put(o.values.coronal);
  h.put(o.values.swing_x);
  h.put(o.values.swing_y);
  h.put(o.values.swing_z);
  h.put(o.num_samples);
  for (int k = 0; k < o.num_samples; ++k) {
    h.put(o.t_s[k]);
    h.put(o.total_value[k]);
    h.put(o.v_sagittal[k]);
    h.put(o.v_coronal[k]);
    h.put(o.v_swing_x[k]);
    h.put(o.v_swing_y[k]);
    h.put(o.v_swing_z[k]);
    h.put(o.x_td_star_m[k]);
    h.put(o.y_td_star_m[k]);
  }
}

// Uniform in [lo, hi) from the generator's raw bits (portable across standard libraries).
double uniform(std::mt19937_64& g, double lo, double hi) {
  const double u = static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

// On the axis range, or (wide) on it widened by 10 % each side, so that some states leave the grid.
double draw_axis(std::mt19937_64& g, const tables::TableView& v, int axis, bool wide) {
  const double lo = v.axes[axis].min, hi = v.axes[axis].max, w = wide ? 0.1 * (hi - lo) : 0.0;
  return uniform(g, lo - w, hi + w);
}

struct Variant {
  const char* name;
  CoordinatorConfig cfg;
  double reach_m;
};

std::vector<Variant> variants() {
  std::vector<Variant> v;
  for (int search = 0; search < 2; ++search)
    for (int prefetch = 0; prefetch < 2; ++prefetch)
      for (int reach = 0; reach < 2; ++reach) {
        static const char* names[2][2][2] = {
            {{"scan", "scan+reach"}, {"scan+prefetch", "scan+prefetch+reach"}},
            {{"fits", "fits+reach"}, {"fits+prefetch", "fits+prefetch+reach"}}};
        CoordinatorConfig c;
        c.search = search == 0 ? CoordinatorConfig::Search::kTableScan : CoordinatorConfig::Search::kFits;
        c.scan.prefetch = prefetch == 1;
        v.push_back({names[search][prefetch][reach], c, reach == 1 ? 0.24 : 0.0});
      }
  // The other refinement paths: subsample refinement with the node scan (kFits
  // and double support), the scan without refinement and with free touchdown
  // velocities and no terminal samples.
  CoordinatorConfig sub;
  sub.search = CoordinatorConfig::Search::kFits;
  sub.refine.mode = CoordinatorConfig::Refinement::Mode::kSubsample;
  sub.fits.node_scan = true;
  sub.fits.num_td_samples = 40;
  v.push_back({"fits+subsample+nodescan", sub, 0.0});
  CoordinatorConfig raw;
  raw.scan.refine = false;
  raw.scan.terminal_step_s = 0.0;
  raw.terminal_swing.free_touchdown_velocity = {true, true, false};
  raw.terminal_swing.touchdown_velocity_mps = {0.0, 0.0, -0.1};
  raw.double_support.num_samples = 9;
  v.push_back({"scan+norefine+free", raw, 0.24});
  return v;
}

// The recorded lines: one per (variant, sagittal set, phase, side): the hash of
// kStatesPerGroup steps' outputs and the first step's decision (for diagnosis).
std::vector<std::string> record(const PolicyTables& tables) {
  std::vector<std::string> lines;
  for (const Variant& var : variants()) {
    Coordinator c;
    if (Coordinator::build(tables, var.cfg, &c) != Status::kOk) {
      lines.push_back(std::string(var.name) + " build failed");
      continue;
    }
    CoordinatorWorkspace ws;
    std::mt19937_64 g(0x5eed0001);
    for (int si = 0; si < tables.num_sagittal; ++si)
      for (int phase = 0; phase < 2; ++phase)
        for (int side = 0; side < 2; ++side) {
          Hash h;
          char first[160] = "";
          for (int n = 0; n < kStatesPerGroup; ++n) {
            CoordinatorInputs in;
            in.phase = phase == 0 ? Phase::kSingleSupport : Phase::kDoubleSupport;
            in.stance = side == 0 ? Side::kLeft : Side::kRight;
            in.sagittal_index = si;
            const double s = side == 0 ? -1.0 : 1.0;  // world y = s * mirrored y
            const bool wide = n % 4 == 3;
            const tables::TableView& sag = tables.sagittal[si].single;
            in.c_m[0] = draw_axis(g, sag, 0, wide);
            in.cdot_mps[0] = draw_axis(g, sag, 1, wide);
            in.c_m[1] = s * draw_axis(g, tables.coronal_single, 0, wide);
            in.cdot_mps[1] = s * draw_axis(g, tables.coronal_single, 1, wide);
            in.p_swing_m[0] = uniform(g, -0.45, 0.45);
            in.pdot_swing_mps[0] = draw_axis(g, tables.swing_x, 1, wide);
            in.p_swing_m[1] = s * uniform(g, 0.0, 0.45);
            in.pdot_swing_mps[1] = s * draw_axis(g, tables.swing_y, 1, wide);
            in.p_swing_m[2] = draw_axis(g, tables.swing_z, 0, wide);
            in.pdot_swing_mps[2] = draw_axis(g, tables.swing_z, 1, wide);
            in.time_in_phase_s = uniform(g, -0.1, 0.25);
            in.max_step_ahead_of_com_m = var.reach_m;
            CoordinatorOutputs out;
            (void)c.step(in, ws, out);
            hash_outputs(out, h);
            if (n == 0)
              std::snprintf(first, sizeof first, "status=%d t=%a x=%a y=%a", static_cast<int>(out.status),
                            out.t_decision_s, out.x_td_m, out.y_td_m);
          }
          char line[320];
          std::snprintf(line, sizeof line, "%s set=%d %s %s %016" PRIx64 " %s", var.name, si,
                        phase == 0 ? "single" : "double", side == 0 ? "left" : "right", h.h, first);
          lines.emplace_back(line);
        }
  }
  return lines;
}

TEST(CoordinatorGolden, OutputsBitwiseEqualToTheRecording) {
  PolicyTables walking;
  StandingTables standing;
  ASSERT_EQ(assemble_policy_tables(stride::tables::embedded_blobs(), &walking, &standing), Status::kOk);
  ASSERT_GE(walking.num_sagittal, 1);
  const std::vector<std::string> got = record(walking);
  if (const char* w = std::getenv("STRIDE_GOLDEN_WRITE"); w != nullptr && std::strcmp(w, "1") == 0) {
    std::ofstream f(STRIDE_POLICY_GOLDEN_PATH);
    for (const std::string& l : got) f << l << "\n";
    ASSERT_TRUE(f.good()) << "cannot write " << STRIDE_POLICY_GOLDEN_PATH;
    GTEST_SKIP() << "recorded " << got.size() << " lines to " << STRIDE_POLICY_GOLDEN_PATH;
  }
  std::ifstream f(STRIDE_POLICY_GOLDEN_PATH);
  ASSERT_TRUE(f.good()) << "cannot read " << STRIDE_POLICY_GOLDEN_PATH;
  std::vector<std::string> want;
  for (std::string l; std::getline(f, l);) want.push_back(l);
  ASSERT_EQ(got.size(), want.size()) << STRIDE_POLICY_GOLDEN_PATH << ": line count";
  int mismatches = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    if (got[i] != want[i]) {
      ++mismatches;
      ADD_FAILURE() << STRIDE_POLICY_GOLDEN_PATH << ":" << i + 1 << "\n  want " << want[i] << "\n  got  "
                    << got[i];
    }
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
