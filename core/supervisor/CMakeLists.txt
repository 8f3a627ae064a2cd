# The safety supervisor's pure checks (issue 8): no OS calls, no heap, no exceptions.
stride_core_module(supervisor SOURCES src/supervisor.cc DEPS stride_core_common stride_core_model)
