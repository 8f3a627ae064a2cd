# Tests of core/policy (issue 4): table views, fits, the ICS coordinator, the
# standing controller, the ICS equivalence proof and the point-mass walker.
stride_add_gtest(policy_grid_test LABELS unit SOURCES grid_test.cc LIBS stride_core_policy)
stride_add_gtest(policy_coordinator_test LABELS unit SOURCES coordinator_test.cc LIBS stride_core_policy TIMEOUT 600)
stride_add_gtest(policy_ics_equivalence_test LABELS unit SOURCES ics_equivalence_test.cc LIBS stride_core_policy)
stride_add_gtest(policy_standing_test LABELS unit SOURCES standing_test.cc LIBS stride_core_policy)
# The point-mass walker and the proofs on the real default tables (embedded blobs).
stride_add_gtest(policy_walker_test LABELS integration SOURCES walker_test.cc
  LIBS stride_pointmass stride_core_policy stride_tables_blobs TIMEOUT 900)
stride_add_gtest(policy_coordinator_golden_test LABELS unit SOURCES coordinator_golden_test.cc
  LIBS stride_core_policy stride_tables_blobs)
target_compile_definitions(policy_coordinator_golden_test PRIVATE
  STRIDE_POLICY_GOLDEN_PATH="${CMAKE_CURRENT_SOURCE_DIR}/golden/coordinator_outputs.txt")
