stride_core_module(lowlevel SOURCES src/force_distribution.cc src/controller.cc
  DEPS stride_core_model stride_core_estimation stride_core_common)
