# The DCM step location and timing adaptation planner (a StepPlanner beside the
# ICS coordinator) and its fixed-size QP solver. Pure computation: no heap, no
# exceptions, no OS calls.
stride_core_module(dcm SOURCES src/dcm_planner.cc DEPS stride_core_common stride_core_policy)
# The StepPlanner seam (core/gait/include/stride/core/gait/step_planner.h): the
# gait module's interface target where it exists, else its include root.
if(TARGET stride_core_gait)
  target_link_libraries(stride_core_dcm PUBLIC stride_core_gait)
else()
  target_include_directories(stride_core_dcm PUBLIC ${PROJECT_SOURCE_DIR}/core/gait/include)
endif()
