# simhost benchmarks (issue 6): physics alone, lockstep in one process, lockstep over
# the inter-process virtual bus. World includes no Simbody header: no SIMBODY needed.
stride_add_benchmark(bench_simhost SOURCES bench_simhost.cc LIBS stride_simhost stride_drivers)
