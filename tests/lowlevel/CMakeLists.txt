# Low-level controller (issue 5).
stride_add_gtest(lowlevel_force_distribution_test LABELS unit SOURCES force_distribution_test.cc
  LIBS stride_core_lowlevel)
stride_add_gtest(lowlevel_controller_test LABELS unit SOURCES controller_test.cc LIBS stride_core_lowlevel)
if(STRIDE_WITH_SIMULATOR)
  # Standing 10 s in the simulator's world with contact (simhost, issue 6).
  # Pushes under the firmware's standing chain: the standing policy on the embedded tables.
  stride_add_gtest(lowlevel_standing_sim_test LABELS integration SOURCES standing_sim_test.cc
    LIBS stride_core_lowlevel stride_core_policy stride_tables_blobs stride_simhost_world TIMEOUT 600)
  # The largest recovered push per direction (bisection, ~70 runs).
  stride_add_gtest(lowlevel_push_limits_test LABELS slow SOURCES push_limits_test.cc
    LIBS stride_core_lowlevel stride_core_policy stride_tables_blobs stride_simhost_world TIMEOUT 900)
endif()
if(STRIDE_WITH_SIMULATOR)
  # Single support: one foot lifted 8 cm and held 2 s under the low level.
  stride_add_gtest(lowlevel_single_support_sim_test LABELS integration SOURCES single_support_sim_test.cc
    LIBS stride_core_lowlevel stride_core_policy stride_tables_blobs stride_simhost_world TIMEOUT 600)
endif()
