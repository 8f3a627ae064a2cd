stride_core_module(model SOURCES src/dynamics.cc DEPS stride_core_common)
