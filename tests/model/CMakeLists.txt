# Robot model and dynamics (issue 5).
stride_add_gtest(model_dynamics_test LABELS unit SOURCES dynamics_test.cc LIBS stride_core_model)
if(STRIDE_WITH_SIMULATOR)
  # Cross-check against the simulator's own Simbody model (simhost, issue 6).
  stride_add_gtest(model_simbody_crosscheck_test LABELS unit SOURCES simbody_crosscheck_test.cc
    LIBS stride_simhost_model stride_core_model SIMBODY)
endif()
