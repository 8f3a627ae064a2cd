stride_add_benchmark(policy_bench SOURCES policy_bench.cc LIBS stride_core_policy)
target_include_directories(policy_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
