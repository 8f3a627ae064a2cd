# tests/: GoogleTest unit and integration tests (ctest labels: unit,
# integration, vcan, slow), Google Benchmark benchmarks (tests/bench/<area>/,
# run by tools/bench), fuzz targets (tests/fuzz/, clang only).
#
# Each area has its own folder and CMakeLists.

# The allocation guard: an OBJECT library so that its malloc/operator new
# definitions are always linked into the test executable itself.
add_library(stride_test_support OBJECT support/alloc_guard.cc)
target_include_directories(stride_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stride_test_support PRIVATE stride_warnings)

stride_add_gtest(alloc_guard_test LABELS unit SOURCES support/alloc_guard_test.cc)

add_subdirectory(tables)
add_subdirectory(policy)
add_subdirectory(gait)       # the gait state machine's transitions, on synthetic estimates
add_subdirectory(dcm)        # the DCM planner and its QP
add_subdirectory(model)
add_subdirectory(estimation)
add_subdirectory(lowlevel)
add_subdirectory(supervisor)
add_subdirectory(drivers)
if(STRIDE_WITH_SIMULATOR)  # simhost/ and what runs on it are not built in e.g. the fuzz build
  add_subdirectory(simhost)
endif()
add_subdirectory(firmware)
if(STRIDE_WITH_SIMULATOR)
  add_subdirectory(experiments)
  add_subdirectory(campaign)
endif()
add_subdirectory(bench)
add_subdirectory(fuzz)
