# The gait state machine and the seam between it and its step planner
# (step_planner.h). Header-only until the state machine moves in.
stride_core_module(gait DEPS stride_core_common stride_core_policy)
