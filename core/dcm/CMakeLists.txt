# The DCM step location and timing adaptation planner (a StepPlanner beside the
# ICS coordinator) and its fixed-size QP solver. Pure computation: no heap, no
# exceptions, no OS calls.
stride_core_module(dcm SOURCES src/dcm_planner.cc DEPS stride_core_common stride_core_policy stride_core_gait)
