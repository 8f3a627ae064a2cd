stride_add_benchmark(bench_firmware_cycle SOURCES bench_firmware_cycle.cc
  LIBS stride_firmware_testing stride_core_supervisor)
target_include_directories(bench_firmware_cycle PRIVATE ${PROJECT_SOURCE_DIR}/tests/firmware)
target_compile_definitions(bench_firmware_cycle PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")
