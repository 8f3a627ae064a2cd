# Stride: walking and balance controller (ICS + DP policies + DBFC) for a
# Sarcos-Primus-class hydraulic humanoid. See README.md and ../shared/DESIGN.md.
cmake_minimum_required(VERSION 3.25)
project(Stride VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Binaries land in <build>/bin (build/bin for the default preset).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(STRIDE_WITH_SIMULATOR "Build simhost and everything that needs Simbody" ON)
option(STRIDE_WITH_BENCHMARKS "Build the Google Benchmark targets under tests/bench" ON)
option(STRIDE_WITH_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(STRIDE_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(StrideOptions)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
if(STRIDE_WITH_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
if(STRIDE_WITH_SIMULATOR)
  find_package(Simbody REQUIRED)
endif()

enable_testing()

# Layers, left to right (DESIGN.md section 2). Each folder depends only on
# those before it; the dependencies are the target links in each folder.
add_subdirectory(tables)     # constants + specs (header-only), blobs added by tools/dp
add_subdirectory(core)       # pure computation, links Eigen (+ table constants) only
add_subdirectory(drivers)    # CAN protocol and buses, links core
add_subdirectory(tools/dp)   # stride-dp: generates and embeds the policy tables (firmware links them)
add_subdirectory(firmware)   # the deployed program, links core + drivers
if(STRIDE_WITH_SIMULATOR)
  add_subdirectory(simhost)  # Simbody robot + emulated CAN nodes
endif()
add_subdirectory(tools)      # the host tools and apps over firmware/ and simhost/
add_subdirectory(tests)

# Say where NDEBUG is forced off (DESIGN.md section 1, Simbody issue #701).
get_property(_stride_simbody_targets GLOBAL PROPERTY STRIDE_SIMBODY_TARGETS)
if(_stride_simbody_targets)
  list(REMOVE_ITEM _stride_simbody_targets "")
  list(LENGTH _stride_simbody_targets _n)
  message(STATUS "Stride: NDEBUG is undefined (-UNDEBUG) in ${_n} Simbody targets, every build type "
                 "(Simbody issue #701): ${_stride_simbody_targets}")
endif()
