# tests/fuzz: libFuzzer targets, one subfolder per area (drivers/, tables/, ...).
# Built only with -DSTRIDE_WITH_FUZZ=ON and clang; tools/fuzz-smoke configures
# build-fuzz/ that way, builds every target and runs each for its share of the
# smoke budget. Targets are registered with stride_add_fuzzer() below.
if(NOT STRIDE_WITH_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "STRIDE_WITH_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

add_custom_target(stride_fuzz_all)
set_property(GLOBAL PROPERTY STRIDE_FUZZ_TARGETS "")

# stride_add_fuzzer(<name> SOURCES <srcs...> LIBS <libs...>)
# A libFuzzer executable in <build>/bin/fuzz/. An optional seed corpus lives in
# tests/fuzz/<area>/corpus/<name>/ (tools/fuzz-smoke uses it if present).
function(stride_add_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS} stride_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin/fuzz)
  add_dependencies(stride_fuzz_all ${name})
  set_property(GLOBAL APPEND PROPERTY STRIDE_FUZZ_TARGETS "${name}|${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
endfunction()

add_subdirectory(drivers)
add_subdirectory(tables)

# The list tools/fuzz-smoke reads: one "name|seed-corpus-dir" per line.
get_property(_targets GLOBAL PROPERTY STRIDE_FUZZ_TARGETS)
string(REPLACE ";" "\n" _lines "${_targets}")
file(WRITE ${CMAKE_BINARY_DIR}/fuzz_targets.txt "${_lines}\n")
