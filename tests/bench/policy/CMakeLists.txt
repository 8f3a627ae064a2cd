stride_add_benchmark(policy_bench SOURCES policy_bench.cc LIBS stride_core_policy)
target_include_directories(policy_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
# The whole cycle on the real embedded tables, kTableScan and kFits side by side.
stride_add_benchmark(policy_real_bench SOURCES policy_real_bench.cc LIBS stride_pointmass stride_core_policy
  stride_tables_blobs)
# compute_floor.h only (header-only, no link): the machine's floor beside the coordinator
target_include_directories(policy_real_bench PRIVATE ${PROJECT_SOURCE_DIR}/firmware/testing/include
  ${PROJECT_SOURCE_DIR}/tests/bench/support)  # planner_bench.h: shared with tests/bench/dcm
