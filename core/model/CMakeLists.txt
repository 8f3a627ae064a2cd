stride_core_module(model SOURCES src/dynamics.cc)
