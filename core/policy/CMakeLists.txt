# The ICS coordinator, table views/interpolation and the standing-balance
# controller (issue 4). Pure computation: no heap after construction, no
# exceptions, no OS calls.
set(_policy_sources src/fit.cc src/coordinator.cc src/standing.cc)
# Assembling tables from blobs needs the embedded-blob list type (tables/, issue 3).
list(APPEND _policy_sources src/policy_tables.cc)
stride_core_module(policy SOURCES ${_policy_sources} DEPS stride_core_common stride_core_tables)
# The coordinator's table scan (kTableScan) is a few short loops over table rows
# per t_td sample; GCC's -O2 "very cheap" vectoriser skips loops whose trip count
# is not a multiple of the vector width. The dynamic cost model vectorises them
# (with a scalar epilogue): measured in tests/bench/policy (policy_real_bench).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/coordinator.cc PROPERTIES COMPILE_OPTIONS "-fvect-cost-model=dynamic")
endif()
