# libFuzzer targets of drivers/ (see ../CMakeLists.txt).
stride_add_fuzzer(fuzz_drivers_protocol SOURCES fuzz_protocol.cc LIBS stride_drivers_proto)
stride_add_fuzzer(fuzz_drivers_bus_map SOURCES fuzz_bus_map.cc LIBS stride_drivers_config)
