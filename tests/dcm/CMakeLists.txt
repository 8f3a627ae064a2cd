# Tests of core/dcm: the fixed-size QP solver, the DCM planner, and the planner
# walking a LIPM point mass in closed loop.
stride_add_gtest(dcm_qp_test LABELS unit SOURCES qp_test.cc LIBS stride_core_dcm)
stride_add_gtest(dcm_planner_test LABELS unit SOURCES planner_test.cc LIBS stride_core_dcm)
stride_add_gtest(dcm_walk_test LABELS unit SOURCES walk_test.cc LIBS stride_core_dcm)
