# The gait state machine of walk mode and its step-planner seam (ICS coordinator
# adapter). Pure computation: no heap, no exceptions, no OS calls.
stride_core_module(gait SOURCES src/gait.cc
  DEPS stride_core_common stride_core_model stride_core_estimation stride_core_lowlevel stride_core_policy)
