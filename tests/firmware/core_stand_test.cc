// The stand mode over the core's real chain (estimator -> standing -> low
// level), run inside the firmware cycle against the fake nodes: it stands,
// its torques are finite and within the limits, and 10,000 cycles do not touch
// the heap. (Balance itself needs physics: that is simhost's test.)
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_guard.h"
#include "rig.h"
#include "stride/firmware/core_stand.h"

namespace fw = stride::firmware;

TEST(CoreStand, RunsInTheCycleWithoutHeap) {
  stride::test::Rig rig;
  // Standing posture: slightly bent knees (a straight knee is a kinematic singularity).
  for (int s = 0; s < 2; ++s) {
    rig.robot.q_raw[s * 4 + 1] = -0.25;  // hip pitch
    rig.robot.q_raw[s * 4 + 3] = 0.5;    // knee
  }
  rig.robot.q_raw[0] = rig.robot.q_raw[2] = rig.robot.q_raw[4] = rig.robot.q_raw[6] = 0.0;
  rig.robot.q_raw[8] = rig.robot.q_raw[9] = rig.robot.q_raw[10] = rig.robot.q_raw[11] = 0.0;
  auto core = std::make_unique<fw::CoreStandController>();
  fw::CycleResources res;
  res.io = &rig.io;
  res.stand = core.get();
  res.walk = &rig.walk;
  res.commands = &rig.commands;
  res.tables_status = stride::core::Status::kOk;
  ASSERT_EQ(rig.cycle.configure(rig.cfg, res), stride::core::Status::kOk);
  ASSERT_EQ(rig.cycle.activate(rig.t_ns), stride::core::Status::kOk);
  ASSERT_TRUE(rig.run_until(fw::Mode::kStand));
  EXPECT_TRUE(core->is_adapter());  // no standing tables given: the CoM-PD adapter
  std::uint64_t allocations = 0;
  double max_hip_y = 0.0;
  for (int i = 0; i < 10000; ++i) {
    {
      stride::test::AllocGuard guard;
      rig.cycle.cycle(rig.t_ns, rig.timing);
      allocations += guard.allocations();
    }
    rig.robot.step();
    rig.t_ns += rig.cfg.period_ns;
    ASSERT_EQ(rig.cycle.mode(), fw::Mode::kStand)
        << "cycle " << i << ": "
        << stride::core::supervisor::to_string(rig.cycle.supervisor().last_trip().verdict.reason);
    for (double t : rig.cycle.last_commands().tau_Nm) ASSERT_TRUE(std::isfinite(t));
    max_hip_y = std::max(max_hip_y, std::fabs(rig.cycle.last_commands().tau_Nm[1]));
  }
  EXPECT_EQ(allocations, 0u);
  // The legs carry the weight: the hip pitch and knee torques are not zero.
  EXPECT_GT(max_hip_y, 1.0);
  EXPECT_GT(std::fabs(rig.cycle.last_commands().tau_Nm[3]), 1.0);
}
