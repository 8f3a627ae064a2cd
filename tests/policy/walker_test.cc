// The closed-loop point-mass walker on the real default tables (the embedded
// blobs of stride_tables_blobs, loaded and validated by the core loader):
// walking from rest, speed changes by switching the sagittal table, lateral
// pushes at five phases of the step, proof (c) (a lateral push makes the
// coronal subsystem prefer an earlier touchdown; the coordinated t_td* comes
// earlier and y_td* wider), and zero heap over a whole walk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "alloc_guard.h"
#include "brute_force.h"
#include "stride/core/policy/coordinator.h"
#include "stride/core/policy/policy_tables.h"
#include "stride/core/policy/standing.h"
#include "stride/pointmass/walker.h"
#include "stride/tables/blobs.h"

namespace {
using namespace stride::core;
using namespace stride::core::policy;
using stride::pointmass::PointMassWalker;

// The default tables: the embedded blobs, or (for tuning experiments) every
// *.stbl in $STRIDE_POLICY_TABLE_DIR, e.g. written by `stride-dp solve`.
struct Real {
  PolicyTables walking;
  StandingTables standing;
  AssemblyReport report;
  Status assembled = Status::kNotReady;
  Status built = Status::kNotReady;
  Coordinator c;
  std::vector<std::vector<std::uint64_t>> files;  // 8-byte aligned copies
  std::vector<std::string> names;
  std::vector<stride::tables::EmbeddedBlob> blobs;
  Real() {
    std::span<const stride::tables::EmbeddedBlob> set = stride::tables::embedded_blobs();
    if (const char* dir = std::getenv("STRIDE_POLICY_TABLE_DIR")) {
      for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() != ".stbl") continue;
        std::ifstream f(e.path(), std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        files.emplace_back((bytes.size() + 7) / 8);
        std::memcpy(files.back().data(), bytes.data(), bytes.size());
        names.push_back(e.path().stem().string());
        blobs.push_back({nullptr, reinterpret_cast<const std::uint8_t*>(files.back().data()), bytes.size()});
      }
      for (std::size_t i = 0; i < blobs.size(); ++i) blobs[i].name = names[i].c_str();
      set = blobs;
      std::printf("tables from %s: %zu blobs\n", dir, blobs.size());
    }
    assembled = assemble_policy_tables(set, &walking, &standing, &report);
    CoordinatorConfig cfg;
    if (const char* e = std::getenv("STRIDE_POLICY_POLISH")) cfg.fits.polish_iterations = std::atoi(e);
    if (const char* e = std::getenv("STRIDE_POLICY_CAND")) cfg.fits.num_candidates = std::atoi(e);
    if (const char* e = std::getenv("STRIDE_POLICY_ACCEPT")) cfg.refine.accept = std::atof(e);
    if (const char* e = std::getenv("STRIDE_POLICY_NODESCAN")) cfg.fits.node_scan = std::atoi(e) != 0;
    if (const char* e = std::getenv("STRIDE_POLICY_H0")) cfg.fits.polish_initial_step = std::atof(e);
    if (const char* e = std::getenv("STRIDE_POLICY_SCAN")) cfg.fits.true_scan_stride = std::atoi(e);
    if (const char* e = std::getenv("STRIDE_POLICY_CAND_IT"))
      cfg.fits.candidate_polish_iterations = std::atoi(e);
    if (const char* e = std::getenv("STRIDE_POLICY_TD_SAMPLES")) cfg.fits.num_td_samples = std::atoi(e);
    if (const char* e = std::getenv("STRIDE_POLICY_REFINE"))
      cfg.refine.mode = static_cast<CoordinatorConfig::Refinement::Mode>(std::atoi(e));
    if (const char* e = std::getenv("STRIDE_POLICY_SEARCH"))
      cfg.search = static_cast<CoordinatorConfig::Search>(std::atoi(e));
    if (const char* e = std::getenv("STRIDE_POLICY_SCAN_REFINE")) cfg.scan.refine = std::atoi(e) != 0;
    if (const char* e = std::getenv("STRIDE_POLICY_SCAN_TERM")) cfg.scan.terminal_step_s = std::atof(e);
    if (assembled == Status::kOk) built = Coordinator::build(walking, cfg, &c);
  }
};
const Real& real() {
  static const Real r;
  return r;
}

#define REQUIRE_TABLES()                                                                                  \
  ASSERT_EQ(real().assembled, Status::kOk)                                                                \
      << "embedded tables: " << to_string(real().assembled) << ", loaded " << real().report.blobs_loaded; \
  ASSERT_EQ(real().built, Status::kOk)

// Write a CSV of the walk when STRIDE_WALKER_CSV_DIR is set (plots, diagnosis).
void maybe_dump(const PointMassWalker& w, const std::string& name) {
  const char* dir = std::getenv("STRIDE_WALKER_CSV_DIR");
  if (dir == nullptr) return;
  std::ofstream f(std::string(dir) + "/" + name + ".csv");
  f << "t,phase,cx,cy,vx,vy,t_dec,x_td,y_td,Vs,Vr,Vx,Vy,Vz\n";
  for (const auto& s : w.log)
    f << s.t_s << "," << static_cast<int>(s.phase) << "," << s.c_rel[0] << "," << s.c_rel[1] << ","
      << s.cdot_w[0] << "," << s.cdot_w[1] << "," << s.t_decision_s << "," << s.x_td_m << "," << s.y_td_m
      << "," << s.values.sagittal << "," << s.values.coronal << "," << s.values.swing_x << ","
      << s.values.swing_y << "," << s.values.swing_z << "\n";
}

void run_until(PointMassWalker& w, double t_end) {
  while (w.s.t_s < t_end && w.step()) {
  }
}

std::string speeds_str(const PointMassWalker& w) {
  std::string r;
  char b[64];
  for (auto [t, v] : stride::pointmass::step_speeds(w)) {
    std::snprintf(b, sizeof b, "%.2f:%.3f ", t, v);
    r += b;
  }
  return r;
}

TEST(Walker, WalksFromRestToVdesWithin3sAndHoldsWithin5Percent) {
  REQUIRE_TABLES();
  const double v_des = 0.56;
  PointMassWalker w(real().c);
  w.v_des_mps = v_des;
  run_until(w, 10.0);
  ASSERT_NEAR(real().c.sagittal_v_des(w.gait().sagittal_index), v_des, 1e-3);
  maybe_dump(w, "walk_from_rest");
  ASSERT_FALSE(w.s.fallen) << "fell at t = " << w.s.t_s << "; steps " << w.s.steps << "; " << speeds_str(w);
  const auto sp = stride::pointmass::step_speeds(w);
  ASSERT_GT(sp.size(), 10u);
  int checked = 0;
  for (auto [t, v] : sp) {
    if (t - 0.6 < 3.0) continue;  // steps that started after 3 s
    EXPECT_NEAR(v, v_des, 0.05 * v_des) << "step ending at " << t << "; " << speeds_str(w);
    ++checked;
  }
  EXPECT_GT(checked, 8);
  // Walking quality figures (printed, compared across searches in the report):
  // mean |step speed - v_des| after 3 s, and the mean summed value at the
  // decision over single support after 3 s (the tables' cost-to-go estimate).
  double err = 0.0, val = 0.0;
  int ne = 0, nv = 0;
  for (auto [t, v] : sp)
    if (t - 0.6 >= 3.0) {
      err += std::fabs(v - v_des);
      ++ne;
    }
  for (const auto& r : w.log)
    if (r.t_s >= 3.0 && r.phase == Phase::kSingleSupport) {
      val += r.values.total();
      ++nv;
    }
  std::printf(
      "steps %d, step widths: last %.3f m; mean |v - v_des| %.4f m/s; mean single-support value %.3f; "
      "speeds %s\n",
      w.s.steps, w.step_width.back(), ne ? err / ne : 0.0, nv ? val / nv : 0.0, speeds_str(w).c_str());
}

double mean_speed(const PointMassWalker& w, double t0, double t1) {
  double sum = 0.0;
  int n = 0;
  for (const auto& s : w.log)
    if (s.t_s >= t0 && s.t_s < t1) {
      sum += s.cdot_w[0];
      ++n;
    }
  return n ? sum / n : 0.0;
}

TEST(Walker, ChangesSpeedWhenTheSagittalTableIsSwitched) {
  REQUIRE_TABLES();
  PointMassWalker w(real().c);
  const double v[3] = {0.63, 0.25, 0.5};
  const double t_switch[3] = {0.0, 5.0, 10.0};
  w.v_des_mps = v[0];
  for (int k = 0; k < 3; ++k) {
    w.v_des_mps = v[k];  // mid-step, no transition logic
    run_until(w, t_switch[k] + 5.0);
    if (w.s.fallen) maybe_dump(w, "speed_switch");
    ASSERT_FALSE(w.s.fallen) << (w.s.stalled ? "stalled in double support at " : "fell at ") << w.s.t_s
                             << " after switching to " << v[k];
    // The last 2 s of each segment: the mean forward speed is near the new v_des
    // (a time average: slow walking takes long, irregular steps).
    const double mean = mean_speed(w, t_switch[k] + 3.0, t_switch[k] + 5.0);
    std::printf("v_des %.2f from %.1f s: mean speed %.3f m/s over [%.1f, %.1f] s\n", v[k], t_switch[k], mean,
                t_switch[k] + 3.0, t_switch[k] + 5.0);
    // Within 15 %: at 0.25 m/s the steps are long and irregular (the paper's Fig. 7
    // does not track exactly either); the speed change itself is asserted.
    EXPECT_NEAR(mean, v[k], 0.15 * v[k]) << "v_des " << v[k];
    if (k > 0) {
      const double prev = mean_speed(w, t_switch[k] - 2.0, t_switch[k]);
      EXPECT_GT(std::fabs(mean - prev), 0.7 * std::fabs(v[k] - v[k - 1]))
          << "speed did not follow the switch";
    }
  }
  maybe_dump(w, "speed_switch");
}

class WalkerPush : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(WalkerPush, RecoversA038mpsLateralVelocityChange) {
  REQUIRE_TABLES();
  const int phase = std::get<0>(GetParam());  // 0..3: 0.0/0.1/0.2/0.3 s after lift-off; 4: double support
  const double dir = std::get<1>(GetParam()) == 0 ? 1.0 : -1.0;  // +1 = to the left
  const double v_des = 0.56;
  PointMassWalker w(real().c);
  w.v_des_mps = v_des;
  run_until(w, 4.0);
  ASSERT_FALSE(w.s.fallen);
  // Wait for the phase of the step.
  const std::size_t n_lo = w.liftoff_times.size(), n_td = w.touchdown_times.size();
  if (phase < 4) {
    while (w.liftoff_times.size() == n_lo && w.step()) {
    }
    const double t_push = w.liftoff_times.back() + 0.1 * phase;
    run_until(w, t_push);
  } else {
    while (w.touchdown_times.size() == n_td && w.step()) {
    }
    run_until(w, w.touchdown_times.back() + 0.04);
  }
  ASSERT_FALSE(w.s.fallen);
  const double t_push = w.s.t_s;
  const double before = mean_speed(w, t_push - 2.0, t_push);
  const double width_before = w.step_width.back();
  w.push(0.0, dir * 0.38);  // 30 N s on 78 kg
  run_until(w, t_push + 5.0);
  maybe_dump(w, "push_p" + std::to_string(phase) + (dir > 0 ? "_left" : "_right"));
  ASSERT_FALSE(w.s.fallen) << "fell at " << w.s.t_s << " after a push at " << t_push << " (gait status "
                           << to_string(w.s.fault) << (w.s.stalled ? ", stalled in double support)" : ")");
  // Recovered: still walking 5 s later, at about the gait it had before the push
  // (the walk may settle on a neighbouring limit cycle: speed within 15 %, step
  // width within 6 cm).
  const double after = mean_speed(w, t_push + 3.0, t_push + 5.0);
  double max_dy = 0.0;  // largest lateral CoM excursion from the stance foot after the push
  for (const auto& r : w.log)
    if (r.t_s >= t_push) max_dy = std::max(max_dy, std::fabs(r.c_rel[1]));
  std::printf(
      "push phase %d dir %+.0f at %.3f s: speed %.3f -> %.3f m/s, width %.3f -> %.3f m, max |c_y| %.3f m\n",
      phase, dir, t_push, before, after, width_before, w.step_width.back(), max_dy);
  EXPECT_NEAR(after, before, 0.15 * before);
  EXPECT_NEAR(w.step_width.back(), width_before, 0.06);
}

INSTANTIATE_TEST_SUITE_P(FivePhasesBothSides, WalkerPush,
                         ::testing::Combine(::testing::Range(0, 5), ::testing::Range(0, 2)));

TEST(Walker, LateralPushMakesCoronalPreferEarlierTouchdownAndCoordinatedWiderEarlier) {
  // Proof (c), as in the paper's Fig. 4: a state of steady walking 0.1 s after
  // lift-off, with and without a 0.38 m/s push toward the swing side.
  REQUIRE_TABLES();
  const Coordinator& c = real().c;
  PointMassWalker w(c);
  w.v_des_mps = 0.56;
  run_until(w, 4.0);
  const std::size_t n_lo = w.liftoff_times.size();
  while (w.liftoff_times.size() == n_lo && w.step()) {
  }
  run_until(w, w.liftoff_times.back() + 0.1);
  ASSERT_FALSE(w.s.fallen);
  CoordinatorInputs in = w.inputs();
  ASSERT_EQ(in.phase, Phase::kSingleSupport);
  const double s = in.stance == Side::kLeft ? -1.0 : 1.0;  // world y of "toward the swing side"
  CoordinatorInputs pushed = in;
  pushed.cdot_mps[1] += s * 0.38;
  CoordinatorWorkspace ws;
  CoordinatorOutputs a, b;
  ASSERT_NE(c.step(in, ws, a), Status::kNonFinite);
  ASSERT_NE(c.step(pushed, ws, b), Status::kNonFinite);
  // The coronal subsystem alone: its preferred t_td = argmin_t min_y V_r(t, y).
  auto coronal_pref = [&](const CoordinatorInputs& x) {
    const auto m = Coordinator::mirror(x);
    double best = 1e30, tb = 0;
    for (int it = 0; it <= 120; ++it) {
      const float t = c.td_max() * it / 120.0f;
      for (int iy = 0; iy <= 50; ++iy) {
        const float y = c.ytd_min() + (c.ytd_max() - c.ytd_min()) * iy / 50.0f;
        const float v = c.full_values(x.sagittal_index, m, t, 0.0f, y).coronal;
        if (v < best) {
          best = v;
          tb = t;
        }
      }
    }
    return tb;
  };
  const double tr_nominal = coronal_pref(in), tr_pushed = coronal_pref(pushed);
  std::printf(
      "coronal prefers t_td %.3f s (nominal) -> %.3f s (pushed); coordinated t_td* %.3f -> %.3f s, "
      "y_td* %.3f -> %.3f m (|y| from the stance foot)\n",
      tr_nominal, tr_pushed, a.t_decision_s, b.t_decision_s, std::fabs(a.y_td_m), std::fabs(b.y_td_m));
  EXPECT_LT(tr_pushed, tr_nominal);
  EXPECT_LT(tr_pushed, b.t_decision_s);  // the paper's ordering: coronal alone earlier than the compromise
  EXPECT_LT(b.t_decision_s, a.t_decision_s);
  EXPECT_GT(s * b.y_td_m, s * a.y_td_m);  // wider: further toward the swing side
  // The Fig. 4 curves are in the outputs: the coronal value's minimum over t moves earlier.
  auto argmin = [](const std::array<float, kMaxTdSamples>& v, int n) {
    return static_cast<int>(std::min_element(v.begin(), v.begin() + n) - v.begin());
  };
  EXPECT_LE(b.t_s[argmin(b.v_coronal, b.num_samples)], a.t_s[argmin(a.v_coronal, a.num_samples)]);
  if (const char* dir = std::getenv("STRIDE_WALKER_CSV_DIR")) {
    std::ofstream f(std::string(dir) + "/fig4_values.csv");
    f << "t,total_nominal,Vs,Vr,Vx,Vy,Vz,total_pushed,Vs_p,Vr_p,Vx_p,Vy_p,Vz_p\n";
    for (int k = 0; k < a.num_samples; ++k)
      f << a.t_s[k] << "," << a.total_value[k] << "," << a.v_sagittal[k] << "," << a.v_coronal[k] << ","
        << a.v_swing_x[k] << "," << a.v_swing_y[k] << "," << a.v_swing_z[k] << "," << b.total_value[k] << ","
        << b.v_sagittal[k] << "," << b.v_coronal[k] << "," << b.v_swing_x[k] << "," << b.v_swing_y[k] << ","
        << b.v_swing_z[k] << "\n";
  }
}

// Proof (a) on the real tables, for EVERY sagittal set: 1000 seeded states per
// set (8000 for the default 8 sets), half of them visited by the walker (single
// support, every 3rd cycle, with random velocity offsets of up to 0.3 m/s on
// both axes), half uniformly random over a box around the walking states. The
// coordinator's decision must come within 1 % of the value range of the
// brute-force minimum over a dense (t_td, x_td, y_td) grid of the interpolated
// sum of the five values. (The fits search can miss this bound; the default
// search is the exact table scan.)
TEST(Walker, DecisionsOnRealTablesWithinOnePercentOfBruteForce) {
  REQUIRE_TABLES();
  const Coordinator& c = real().c;
  constexpr int kWalkStates = 500, kRandomStates = 500;
  std::vector<CoordinatorInputs> pool;
  {
    PointMassWalker w(c);
    w.v_des_mps = 0.56;
    while (static_cast<int>(pool.size()) < kWalkStates && w.step())
      if (w.s.phase == Phase::kSingleSupport && (w.log.size() % 3) == 0) {
        // The gait's walking states without its search bounds (the x_td latch, the
        // reach bound): the brute force minimises over the free grid.
        CoordinatorInputs in = w.inputs();
        in.latch_x_td_below_s = 0.0;
        in.latched_x_td_valid = false;
        in.max_step_ahead_of_com_m = 0.0;
        pool.push_back(in);
      }
    ASSERT_FALSE(w.s.fallen);
    ASSERT_EQ(static_cast<int>(pool.size()), kWalkStates);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto r = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };
  CoordinatorWorkspace ws;
  CoordinatorOutputs out;
  stride::test::BruteForceStats all;
  for (int si = 0; si < c.num_sagittal(); ++si) {
    stride::test::BruteForceStats stats;
    const double v_des = c.sagittal_v_des(si);
    for (int n = 0; n < kWalkStates + kRandomStates; ++n) {
      CoordinatorInputs in;
      if (n < kWalkStates) {
        in = pool[static_cast<std::size_t>(n)];
        in.cdot_mps[0] += r(-0.3, 0.3);
        in.cdot_mps[1] += r(-0.3, 0.3);
      } else {
        in.phase = Phase::kSingleSupport;
        in.stance = U(rng) < 0.5 ? Side::kLeft : Side::kRight;
        const double sg = in.stance == Side::kLeft ? -1.0 : 1.0;  // world y toward the swing side
        in.c_m[0] = r(-0.2, 0.3);
        in.cdot_mps[0] = r(v_des - 0.5, v_des + 0.5);
        in.c_m[1] = sg * r(-0.05, 0.2);
        in.cdot_mps[1] = sg * r(-0.5, 0.5);
        in.p_swing_m[0] = r(-0.4, 0.4);
        in.p_swing_m[1] = sg * r(0.1, 0.35);
        in.p_swing_m[2] = r(0.0, 0.1);
        in.pdot_swing_mps[0] = r(-1.5, 2.5);
        in.pdot_swing_mps[1] = sg * r(-1.0, 1.0);
        in.pdot_swing_mps[2] = r(-0.6, 0.6);
      }
      in.sagittal_index = si;
      ASSERT_NE(c.step(in, ws, out), Status::kNonFinite);
      const auto bf = stride::test::brute_force(c, in, 121, 91, 51);
      stats.add(c, in, out, bf);
      all.add(c, in, out, bf);
      EXPECT_LE(stats.last_excess, 0.01 * bf.range) << "set " << si << " (v_des " << v_des << ") state " << n;
      if (std::getenv("STRIDE_BF_VERBOSE") && stats.last_excess > 0.05) {
        const auto m = Coordinator::mirror(in);
        const float s = in.stance == Side::kLeft ? -1.0f : 1.0f;
        const auto vd = c.full_values(si, m, out.t_decision_s, out.x_td_m, s * out.y_td_m);
        const auto vb = c.full_values(si, m, bf.t, bf.x, bf.y);
        std::printf(
            "set %d excess %.3f: coord t %.3f x %.3f y %.3f [%.3f %.3f %.3f %.3f %.3f] bf t %.3f x %.3f y "
            "%.3f [%.3f %.3f %.3f %.3f %.3f] range %.3g\n",
            si, stats.last_excess, out.t_decision_s, out.x_td_m, s * out.y_td_m, vd.sagittal, vd.coronal,
            vd.swing_x, vd.swing_y, vd.swing_z, bf.t, bf.x, bf.y, vb.sagittal, vb.coronal, vb.swing_x,
            vb.swing_y, vb.swing_z, bf.range);
      }
    }
    EXPECT_EQ(stats.n, kWalkStates + kRandomStates);
    std::printf("set %d (v_des %.2f): %s\n", si, v_des, stats.summary().c_str());
  }
  EXPECT_EQ(all.n, c.num_sagittal() * (kWalkStates + kRandomStates));
  std::printf("real tables, all sets: %s\n", all.summary().c_str());
}

TEST(Walker, WholeWalkAllocatesNothing) {
  REQUIRE_TABLES();
  PointMassWalker w(real().c);
  w.v_des_mps = 0.56;
  w.log.reserve(5000);
  w.touchdown_times.reserve(100);
  w.touchdown_cx.reserve(100);
  w.step_width.reserve(100);
  w.liftoff_times.reserve(100);
  stride::test::AllocGuard guard;
  run_until(w, 10.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_FALSE(w.s.fallen);
}

// CoordinatorConfig::TableScan::prefetch is a cache hint only: over a pushed walk (single
// and double support, both sides, every set's tables touched by the same
// states) every output of a coordinator with it equals the one without, bit for bit.
TEST(Walker, PrefetchChangesNoOutput) {
  REQUIRE_TABLES();
  CoordinatorConfig with, without;
  with.scan.prefetch = true;
  without.scan.prefetch = false;
  Coordinator a, b;
  ASSERT_EQ(Coordinator::build(real().walking, with, &a), Status::kOk);
  ASSERT_EQ(Coordinator::build(real().walking, without, &b), Status::kOk);
  PointMassWalker w(a);
  w.v_des_mps = 0.56;
  CoordinatorWorkspace wsa, wsb;
  CoordinatorOutputs oa, ob;
  int compared = 0, single = 0;
  double next_push = 2.0, dir = 1.0;
  while (w.s.t_s < 8.0 && w.step()) {
    if (w.s.t_s >= next_push) {
      w.push(0.0, dir * 0.3);
      dir = -dir;
      next_push += 2.0;
    }
    for (int si = 0; si < a.num_sagittal(); ++si) {
      CoordinatorInputs in = w.inputs();
      in.sagittal_index = si;
      const Status sa = a.step(in, wsa, oa), sb = b.step(in, wsb, ob);
      ASSERT_EQ(sa, sb);
      ASSERT_EQ(std::memcmp(&oa.cddot_des_mps2, &ob.cddot_des_mps2, sizeof oa.cddot_des_mps2), 0) << w.s.t_s;
      ASSERT_EQ(
          std::memcmp(&oa.pddot_swing_des_mps2, &ob.pddot_swing_des_mps2, sizeof oa.pddot_swing_des_mps2), 0);
      ASSERT_EQ(oa.t_decision_s, ob.t_decision_s);
      ASSERT_EQ(oa.x_td_m, ob.x_td_m);
      ASSERT_EQ(oa.y_td_m, ob.y_td_m);
      ASSERT_EQ(oa.tau_x_Nm, ob.tau_x_Nm);
      ASSERT_EQ(oa.tau_y_Nm, ob.tau_y_Nm);
      ASSERT_EQ(oa.transition_due, ob.transition_due);
      ASSERT_EQ(oa.out_of_range, ob.out_of_range);
      ASSERT_EQ(oa.num_samples, ob.num_samples);
      ASSERT_EQ(oa.total_value, ob.total_value);
      ++compared;
      if (in.phase == Phase::kSingleSupport) ++single;
    }
  }
  EXPECT_FALSE(w.s.fallen);
  EXPECT_GT(single, 1000);
  EXPECT_GT(compared, single);
}

TEST(Standing, RealStandTablesRecoverForwardPushes) {
  // The two 2-D standing policies on the real tables (paper VI, Fig. 8): forward
  // pushes on the LIPM (origin midway between the feet), up to close to the
  // capture bound omega * l_f = 0.32 m/s beyond which no CoP within the feet can
  // stop the CoM without a step (0.4 m/s falls, as it must).
  REQUIRE_TABLES();
  ASSERT_TRUE(real().report.standing_complete);
  StandingController sc;
  ASSERT_EQ(
      StandingController::build(real().standing.stand_x, real().standing.stand_y, StandingConfig{}, &sc),
      Status::kOk);
  for (double push : {0.1, 0.2, 0.28}) {
    StandingInputs in;
    in.cdot_mps[0] = push;
    in.cdot_mps[1] = 0.3 * push;
    StandingOutputs out;
    double max_c = 0.0;
    const double dt = 0.0025, w2 = 9.81 / 0.95;
    for (int k = 0; k < 1600; ++k) {  // 4 s, exact LIPM steps with tau held
      ASSERT_NE(sc.step(in, out), Status::kNonFinite);
      for (int a = 0; a < 2; ++a) {
        const double u = (a == 0 ? out.tau_y_Nm : out.tau_x_Nm) / (78.0 * 0.95), w = std::sqrt(w2);
        const double c0 = in.c_m[a] + u / w2, v0 = in.cdot_mps[a];
        in.c_m[a] = -u / w2 + c0 * std::cosh(w * dt) + v0 / w * std::sinh(w * dt);
        in.cdot_mps[a] = c0 * w * std::sinh(w * dt) + v0 * std::cosh(w * dt);
      }
      max_c = std::max(max_c, std::fabs(in.c_m[0]));
      // The CoP stays within the two-foot support (|tau_y| <= l_f m g).
      ASSERT_LE(std::fabs(out.tau_y_Nm), 0.10 * 78.0 * 9.81 * 1.05);
    }
    std::printf("standing push %.1f m/s: max |c_x| %.3f m, final c (%.4f, %.4f) m\n", push, max_c, in.c_m[0],
                in.c_m[1]);
    EXPECT_LT(std::fabs(in.c_m[0]), 0.01);
    EXPECT_LT(std::fabs(in.c_m[1]), 0.01);
    EXPECT_LT(std::fabs(in.cdot_mps[0]), 0.02);
  }
}

}  // namespace
