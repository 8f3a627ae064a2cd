stride_core_module(common SOURCES src/status.cc)
