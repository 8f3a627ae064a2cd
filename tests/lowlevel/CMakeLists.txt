# Low-level controller (issue 5).
stride_add_gtest(lowlevel_force_distribution_test LABELS unit SOURCES force_distribution_test.cc
  LIBS stride_core_lowlevel)
stride_add_gtest(lowlevel_controller_test LABELS unit SOURCES controller_test.cc LIBS stride_core_lowlevel)
