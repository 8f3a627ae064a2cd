# Tests of core/policy (issue 4): table views, fits, the ICS coordinator, the
# standing controller, the ICS equivalence proof and the point-mass walker.
stride_add_gtest(policy_grid_test LABELS unit SOURCES grid_test.cc LIBS stride_core_policy)
stride_add_gtest(policy_coordinator_test LABELS unit SOURCES coordinator_test.cc LIBS stride_core_policy)
stride_add_gtest(policy_ics_equivalence_test LABELS unit SOURCES ics_equivalence_test.cc LIBS stride_core_policy)
