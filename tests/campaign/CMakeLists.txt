# tests/campaign: stride-campaign (tools/campaign): the generator, parsing and statistics,
# and small real campaigns.
stride_add_gtest(campaign_test LABELS unit SOURCES campaign_test.cc LIBS stride_campaign)
target_compile_definitions(campaign_test PRIVATE STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A small real campaign (6 episodes of 3 s): the same episodes.csv on 1 and 2 jobs, a
# failure reproduced alone; and under mpirun -np 2 when the tool was built with MPI.
find_package(MPI COMPONENTS C QUIET)  # as tools/campaign did (its result is not in this scope)
set(_cg_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
add_test(NAME campaign_jobs_determinism
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/determinism_test.sh local $<TARGET_FILE:stride-campaign>
          ${CMAKE_CURRENT_SOURCE_DIR}/mini.json ${CMAKE_BINARY_DIR}/campaign-test/jobs)
set_tests_properties(campaign_jobs_determinism PROPERTIES LABELS integration TIMEOUT 300)
if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME campaign_mpi_determinism
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/determinism_test.sh mpi $<TARGET_FILE:stride-campaign>
            ${CMAKE_CURRENT_SOURCE_DIR}/mini.json ${CMAKE_BINARY_DIR}/campaign-test/mpi ${MPIEXEC_EXECUTABLE})
  set_tests_properties(campaign_mpi_determinism PROPERTIES LABELS integration TIMEOUT 300 ENVIRONMENT "${_cg_env}")
else()
  message(STATUS "Stride: campaign_mpi_determinism not registered (stride-campaign built without MPI or no mpirun)")
endif()
