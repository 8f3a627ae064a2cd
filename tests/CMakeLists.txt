# tests/: GoogleTest unit and integration tests (ctest labels: unit,
# integration, vcan, slow), Google Benchmark benchmarks (tests/bench/<area>/,
# run by tools/bench), fuzz targets (tests/fuzz/, clang only).
#
# Each area has its own folder and CMakeLists; a missing folder is skipped.

# The allocation guard: an OBJECT library so that its malloc/operator new
# definitions are always linked into the test executable itself.
add_library(stride_test_support OBJECT support/alloc_guard.cc)
target_include_directories(stride_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stride_test_support PRIVATE stride_warnings)

stride_add_gtest(alloc_guard_test LABELS unit SOURCES support/alloc_guard_test.cc)

foreach(area foundation tables policy gait dcm model estimation lowlevel supervisor drivers simhost firmware integration experiments campaign bench fuzz)
  if(area STREQUAL "simhost" AND NOT STRIDE_WITH_SIMULATOR)
    continue()  # simhost/ is not built (e.g. the fuzz build): its tests have nothing to test
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
