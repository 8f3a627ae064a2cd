# The DCM planner's cycle beside the ICS coordinator's (real embedded tables) and
# the machine's compute floor, in one run.
if(TARGET stride_tables_blobs AND TARGET stride_core_dcm)
  stride_add_benchmark(dcm_bench SOURCES dcm_bench.cc LIBS stride_core_dcm stride_pointmass stride_core_policy stride_tables_blobs)
  # lipm_walk.h (the DCM walk states), compute_floor.h (header-only, no link)
  target_include_directories(dcm_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/dcm ${PROJECT_SOURCE_DIR}/firmware/include)
endif()
