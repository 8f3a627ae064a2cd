# Google Benchmark targets, one subfolder per area (created by each area).
# Binaries land in <build>/bin/bench/; tools/bench runs them all and writes JSON.
if(NOT STRIDE_WITH_BENCHMARKS)
  return()
endif()
add_subdirectory(tables)
add_subdirectory(policy)
add_subdirectory(dcm)
add_subdirectory(lowlevel)
add_subdirectory(drivers)
add_subdirectory(firmware)
if(STRIDE_WITH_SIMULATOR)
  add_subdirectory(simhost)
endif()
