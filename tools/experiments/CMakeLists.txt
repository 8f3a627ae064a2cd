# tools/experiments: the experiment runners (issue 9). Added from
# tests/experiments/CMakeLists.txt, which CMake reaches after firmware/ and
# simhost/ (tools/ comes before them), so the targets below can be checked for.
# Needs: stride_firmware_core (firmware + core chain), stride_simhost (Simbody),
# stride_tables_blobs (the embedded policy tables).
if(NOT (TARGET stride_firmware_core AND TARGET stride_simhost AND TARGET stride_tables_blobs))
  message(STATUS "Stride: tools/experiments skipped (needs stride_firmware_core, stride_simhost, stride_tables_blobs)")
  return()
endif()
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(_exp_dir ${PROJECT_SOURCE_DIR}/tools/experiments)
add_library(stride_experiments STATIC ${_exp_dir}/runner.cc)
target_include_directories(stride_experiments PUBLIC ${_exp_dir})
target_link_libraries(stride_experiments PUBLIC stride_simhost stride_firmware_core stride_drivers stride_tables_blobs
  PRIVATE nlohmann_json::nlohmann_json stride_warnings)


foreach(_exe stride-experiment stride-demo)
  if(_exe STREQUAL "stride-experiment")
    add_executable(${_exe} ${_exp_dir}/experiment_main.cc)
  else()
    add_executable(${_exe} ${_exp_dir}/demo_main.cc)
  endif()
  target_link_libraries(${_exe} PRIVATE stride_experiments CLI11::CLI11 nlohmann_json::nlohmann_json stride_warnings)
  target_compile_definitions(${_exe} PRIVATE
    STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
    STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

endforeach()

# stride-pointmass: the DEVELOPMENT STAND-IN (the point-mass walker of
# tools/pointmass on the core gait + the real coordinator), no Simbody, no firmware.
add_executable(stride-pointmass ${_exp_dir}/pointmass_main.cc)
target_link_libraries(stride-pointmass PRIVATE stride_pointmass stride_core_policy stride_tables_blobs CLI11::CLI11
  nlohmann_json::nlohmann_json stride_warnings)
