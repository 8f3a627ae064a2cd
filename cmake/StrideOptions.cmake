# Shared compile settings and helper functions for Stride targets.

# Warnings for all Stride code.
add_library(stride_warnings INTERFACE)
target_compile_options(stride_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual)

# The core contract: no exceptions, no RTTI, warnings are errors.
add_library(stride_core_flags INTERFACE)
target_link_libraries(stride_core_flags INTERFACE stride_warnings)
target_compile_options(stride_core_flags INTERFACE -fno-exceptions -fno-rtti -Werror)

if(STRIDE_SANITIZE)
  message(STATUS "Stride: sanitizers enabled for all targets: ${STRIDE_SANITIZE}")
  # No vptr check: the core builds with -fno-rtti, so its polymorphic classes (the step
  # planners) have no typeinfo for UBSan's dynamic-type check to refer to.
  add_compile_options(-fsanitize=${STRIDE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  if(STRIDE_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize=vptr)
  endif()
  add_link_options(-fsanitize=${STRIDE_SANITIZE})
endif()

# stride_simbody_target(<target>)
# Debian's Simbody 3.7 was built without NDEBUG; including its headers with
# -DNDEBUG crashes in realizeTopology() (Simbody issue #701, DESIGN.md section 1).
# Every target that includes Simbody headers must call this: it undefines NDEBUG
# after the build type's flags in every build type, links Simbody, and adds
# STRIDE_SIMBODY_TARGET; cmake/simbody_ndebug_guard.h is force-included into each
# of its sources and stops the build if NDEBUG is still defined.
function(stride_simbody_target tgt)
  target_compile_options(${tgt} PRIVATE -UNDEBUG -include ${PROJECT_SOURCE_DIR}/cmake/simbody_ndebug_guard.h)
  target_compile_definitions(${tgt} PRIVATE STRIDE_SIMBODY_TARGET=1)
  # Simbody 3.7's index types are ambiguous under C++20's reversed operator==
  # (SimTK_DEFINE_UNIQUE_INDEX_TYPE, e.g. ContactGeometry.h:840): compile as C++17.
  set_target_properties(${tgt} PROPERTIES CXX_STANDARD 17)
  target_include_directories(${tgt} SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
  target_link_libraries(${tgt} PRIVATE ${Simbody_LIBRARIES})
  get_property(_listed GLOBAL PROPERTY STRIDE_SIMBODY_TARGETS)
  set_property(GLOBAL PROPERTY STRIDE_SIMBODY_TARGETS "${_listed};${tgt}")
endfunction()

add_custom_target(stride_unit_tests)

# stride_add_gtest(<name> LABELS <labels...> SOURCES <srcs...> LIBS <libs...> [SIMBODY] [TIMEOUT s])
# One test executable registered with ctest under the given labels
# (unit, integration, vcan, slow). Every test links the allocation guard.
function(stride_add_gtest name)
  cmake_parse_arguments(A "SIMBODY" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE stride_test_support GTest::gtest GTest::gtest_main
    stride_warnings ${A_LIBS})
  if(A_SIMBODY)
    stride_simbody_target(${name})
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  add_test(NAME ${name} COMMAND ${name} --gtest_color=no)
  set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT})
  # `stride_unit_tests` builds just the unit-labelled tests (the ASan CI stage).
  if("unit" IN_LIST A_LABELS)
    add_dependencies(stride_unit_tests ${name})
  endif()
endfunction()

# stride_add_benchmark(<name> SOURCES <srcs...> LIBS <libs...> [SIMBODY])
# A Google Benchmark executable in <build>/bin/bench/, run by tools/bench.
function(stride_add_benchmark name)
  if(NOT STRIDE_WITH_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "SIMBODY" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE benchmark::benchmark benchmark::benchmark_main
    stride_warnings ${A_LIBS})
  if(A_SIMBODY)
    stride_simbody_target(${name})
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/bench)
endfunction()
