# Tests of the DP generator (tools/dp), the blob format and loader (core/tables)
# and the embedded default table set (tables/).
stride_add_gtest(tables_blob_loader_test LABELS unit SOURCES blob_loader_test.cc LIBS stride_dp stride_core_tables)
stride_add_gtest(tables_embedded_test LABELS unit SOURCES embedded_tables_test.cc LIBS stride_tables_blobs stride_core_tables)
stride_add_gtest(tables_dp_ground_truth_test LABELS unit SOURCES dp_ground_truth_test.cc LIBS stride_dp TIMEOUT 120)
# The unit run skips the refinement studies of the stance and standing tables (tens of
# seconds); they run as their own test labelled slow.
set_tests_properties(tables_dp_ground_truth_test PROPERTIES ENVIRONMENT "GTEST_FILTER=-GroundTruthRefinement.*")
add_test(NAME tables_dp_ground_truth_refinement COMMAND tables_dp_ground_truth_test --gtest_color=no
  --gtest_filter=GroundTruthRefinement.*)
set_tests_properties(tables_dp_ground_truth_refinement PROPERTIES LABELS slow TIMEOUT 600)
stride_add_gtest(tables_solver_agreement_test LABELS unit SOURCES solver_agreement_test.cc LIBS stride_dp TIMEOUT 120)
stride_add_gtest(tables_spec_test LABELS unit SOURCES spec_test.cc LIBS stride_dp)
target_compile_definitions(tables_spec_test PRIVATE STRIDE_SPEC_DIR="${PROJECT_SOURCE_DIR}/tables/specs")
# stride-dp inspect: exit 0 on a good blob, non-zero on anything else.
add_test(NAME tables_dp_inspect_good COMMAND stride-dp inspect ${CMAKE_BINARY_DIR}/tables/stand_x.stbl)
add_test(NAME tables_dp_inspect_bad COMMAND stride-dp inspect ${PROJECT_SOURCE_DIR}/tables/specs/stand_x.json)
set_tests_properties(tables_dp_inspect_good tables_dp_inspect_bad PROPERTIES LABELS unit)
set_tests_properties(tables_dp_inspect_bad PROPERTIES WILL_FAIL TRUE)
# The ASan stage builds only `stride_unit_tests`: the inspect tests need stride-dp and the blobs.
add_dependencies(stride_unit_tests stride-dp stride_tables_blobs)
