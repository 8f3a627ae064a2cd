# simhost benchmarks (issue 6): physics alone, lockstep in one process, lockstep over
# the inter-process virtual bus. World includes no Simbody header: no SIMBODY needed.
stride_add_benchmark(bench_simhost SOURCES bench_simhost.cc LIBS stride_sim_inprocess stride_drivers)
# Lockstep with the firmware cycle (FirmwareCycle + CanRobotIo + core stand chain on the
# embedded tables) and the simulator in one thread.
stride_add_benchmark(bench_simhost_firmware SOURCES bench_firmware_pair.cc
  LIBS stride_firmware_core stride_simhost stride_drivers)
target_compile_definitions(bench_simhost_firmware PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")
