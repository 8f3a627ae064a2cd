# tests/campaign: stride-campaign (tools/campaign). The tool is built from here, after
# tests/experiments has added the runner library it drives.
add_subdirectory(${PROJECT_SOURCE_DIR}/tools/campaign ${CMAKE_BINARY_DIR}/tools/campaign)

if(TARGET stride_campaign)
  stride_add_gtest(campaign_test LABELS unit SOURCES campaign_test.cc LIBS stride_campaign)
  target_compile_definitions(campaign_test PRIVATE STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
