# simhost tests (issue 6). Every target here includes Simbody: SIMBODY.
stride_add_gtest(simhost_robot_model_test LABELS unit SIMBODY
  SOURCES robot_model_test.cc LIBS stride_simhost_model)
stride_add_gtest(simhost_world_test LABELS unit
  SOURCES world_test.cc LIBS stride_simhost_world stride_core_model)
stride_add_gtest(simhost_session_test LABELS integration
  SOURCES session_test.cc LIBS stride_simhost)
