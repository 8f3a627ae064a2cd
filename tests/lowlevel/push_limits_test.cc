// The largest push the simulated robot recovers from under the firmware's
// standing chain (standing policy, and the CoM PD adapter), per direction:
// bisection over the impulse of a 0.1 s push at the torso CoM. Prints the
// figures and asserts floors (label slow: ~70 simulated runs).
#include <gtest/gtest.h>

#include "stand_sim_harness.h"

namespace {

using namespace stride::test::stand;

// Largest recovered impulse per direction (bisection to 0.5 N s on [0, 60]).
double largest_recovered(StandHigh high, double dir_deg) {
  double lo = 0.0, hi = 60.0;
  while (hi - lo > 0.5) {
    const double mid = 0.5 * (lo + hi);
    (run_push(high, mid, dir_deg).recovered ? lo : hi) = mid;
  }
  return lo;
}

TEST(StandingPush, LargestRecoveredPushes) {
  ASSERT_TRUE(standing_policy().ready());
  const double dirs[] = {0, 180, 90, -90, 45, -135};
  double side_min = 1e9, fwd = 0;
  for (double d : dirs) {
    const double jp = largest_recovered(StandHigh::kPolicy, d);
    const double jd = largest_recovered(StandHigh::kPd, d);
    std::printf(
        "largest recovered push at %4.0f deg (0.1 s at the torso CoM): policy %.1f N s, PD %.1f N s\n", d, jp,
        jd);
    if (d == 90 || d == -90) side_min = std::min(side_min, jp);
    if (d == 0) fwd = jp;
  }
  // LIPM capture limits of the support polygon for a 0.1 s push (CoP held at
  // the edge from the push on): side (0.10 + w_f = 0.15 m) ~44 N s, forward (l_f) 29 N s.
  EXPECT_GE(side_min, 25.0);
  EXPECT_GE(fwd, 15.0);
}

}  // namespace
