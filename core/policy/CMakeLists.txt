# The ICS coordinator, table views/interpolation and the standing-balance
# controller (issue 4). Pure computation: no heap after construction, no
# exceptions, no OS calls.
stride_core_module(policy
  SOURCES src/fit.cc src/coordinator.cc src/standing.cc
  DEPS stride_core_common stride_core_tables)
