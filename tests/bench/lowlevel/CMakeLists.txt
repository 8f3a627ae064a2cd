# Model dynamics + estimation + low level (issue 5). Target: median <= 15 us, zero heap.
stride_add_benchmark(bench_lowlevel SOURCES bench_lowlevel.cc
  LIBS stride_core_lowlevel stride_test_support)
