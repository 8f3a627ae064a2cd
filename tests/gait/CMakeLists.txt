# Tests of core/gait: every transition of the gait state machine on synthetic
# estimates with a scripted step planner, and the ICS planner on synthetic tables.
stride_add_gtest(gait_test LABELS unit SOURCES gait_test.cc LIBS stride_core_gait stride_core_dcm)
target_include_directories(gait_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/policy)
