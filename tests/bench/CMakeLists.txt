# Google Benchmark targets, one subfolder per area (created by each area).
# Binaries land in <build>/bin/bench/; tools/bench runs them all and writes JSON.
if(NOT STRIDE_WITH_BENCHMARKS)
  return()
endif()
file(GLOB _bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${_bench_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
