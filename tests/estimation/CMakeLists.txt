# State estimation (issue 5).
stride_add_gtest(estimation_test LABELS unit SOURCES estimator_test.cc LIBS stride_core_estimation)
if(STRIDE_WITH_SIMULATOR)
  # Against the simulator's ground truth (simhost, issue 6), controller in the loop.
  stride_add_gtest(estimation_sim_test LABELS integration SOURCES estimator_sim_test.cc
    LIBS stride_core_estimation stride_core_lowlevel stride_simhost_world TIMEOUT 600)
endif()
