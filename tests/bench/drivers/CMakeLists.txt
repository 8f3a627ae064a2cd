# Benchmarks of drivers/: codec ns per frame, per-cycle bus cost per implementation.
stride_add_benchmark(bench_drivers SOURCES bench_drivers.cc LIBS stride_drivers stride_test_echo_nodes stride_firmware_lib)
