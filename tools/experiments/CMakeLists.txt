# tools/experiments: the experiment runners: the firmware (stride_firmware_core)
# against the simulated robot (stride_simhost) on the embedded policy tables.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(_exp_dir ${CMAKE_CURRENT_SOURCE_DIR})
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
