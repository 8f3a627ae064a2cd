# stride-jitter: the real firmware loop against a robot on CAN, timing report beside cyclictest.
add_executable(stride-jitter main.cc)
target_link_libraries(stride-jitter PRIVATE stride_firmware_lib stride_drivers CLI11::CLI11 stride_warnings)
target_compile_definitions(stride-jitter PRIVATE
  STRIDE_FW_DEFAULT_CONFIG_PATH="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")
if(TARGET stride_firmware_core)
  target_link_libraries(stride-jitter PRIVATE stride_firmware_core)
endif()
# simhost is added after firmware/ (top-level order): test for it at generate time.
target_link_libraries(stride-jitter PRIVATE $<$<TARGET_EXISTS:stride_simhost>:stride_simhost>)
target_compile_definitions(stride-jitter PRIVATE $<$<TARGET_EXISTS:stride_simhost>:STRIDE_JITTER_HAVE_SIM=1>)
