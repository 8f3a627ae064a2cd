# The ICS coordinator, table views/interpolation and the standing-balance
# controller. Pure computation: no heap after construction, no exceptions, no
# OS calls.
stride_core_module(policy
  SOURCES src/fit.cc src/coordinator.cc src/terminal_swing.cc src/search_scan.cc src/search_fits.cc src/standing.cc
          src/policy_tables.cc
  DEPS stride_core_common stride_core_tables)
# The table scan (kTableScan) is a few short loops over table rows per t_td
# sample; GCC's -O2 "very cheap" vectoriser skips loops whose trip count is not
# a multiple of the vector width. The dynamic cost model vectorises them (with a
# scalar epilogue): measured in tests/bench/policy (policy_real_bench).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/search_scan.cc PROPERTIES COMPILE_OPTIONS "-fvect-cost-model=dynamic")
endif()
