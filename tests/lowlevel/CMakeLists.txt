# Low-level controller (issue 5).
stride_add_gtest(lowlevel_force_distribution_test LABELS unit SOURCES force_distribution_test.cc
  LIBS stride_core_lowlevel)
stride_add_gtest(lowlevel_controller_test LABELS unit SOURCES controller_test.cc LIBS stride_core_lowlevel)
if(TARGET stride_simhost_world)
  # Standing 10 s in the simulator's world with contact (simhost, issue 6).
  stride_add_gtest(lowlevel_standing_sim_test LABELS integration SOURCES standing_sim_test.cc
    LIBS stride_core_lowlevel stride_simhost_world TIMEOUT 600)
endif()
