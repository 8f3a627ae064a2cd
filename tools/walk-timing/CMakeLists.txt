# stride-walk-timing: the firmware cycle's compute time while the simulated robot
# walks (a measuring tool: it needs the closed loop to reach walking states).
add_executable(stride-walk-timing main.cc)
target_link_libraries(stride-walk-timing PRIVATE stride_experiments stride_firmware_testing CLI11::CLI11 stride_warnings)
target_compile_definitions(stride-walk-timing PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
