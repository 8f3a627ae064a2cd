# stride-jitter: the real firmware loop against a robot on CAN, timing report beside cyclictest.
add_executable(stride-jitter main.cc)
target_link_libraries(stride-jitter PRIVATE stride_firmware_testing stride_simhost CLI11::CLI11 stride_warnings)
target_compile_definitions(stride-jitter PRIVATE
  STRIDE_FW_DEFAULT_CONFIG_PATH="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")
