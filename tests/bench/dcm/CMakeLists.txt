# The DCM planner's cycle beside the ICS coordinator's (real embedded tables) and
# the machine's compute floor, in one run.
stride_add_benchmark(dcm_bench SOURCES dcm_bench.cc LIBS stride_core_dcm stride_pointmass stride_core_policy
  stride_tables_blobs stride_firmware_testing)
target_include_directories(dcm_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/dcm  # lipm_walk.h
  ${PROJECT_SOURCE_DIR}/tests/bench/support)  # planner_bench.h
