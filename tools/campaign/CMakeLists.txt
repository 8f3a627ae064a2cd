# tools/campaign: stride-campaign, success rates over many seeded episodes (issue 16).
# Added from tests/campaign/CMakeLists.txt, after tools/experiments (whose runner
# library, stride_experiments, it drives). MPI is optional: without libopenmpi-dev the
# tool builds for one machine and says so.
if(NOT TARGET stride_experiments)
  message(STATUS "Stride: tools/campaign skipped (needs stride_experiments)")
  return()
endif()
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(MPI COMPONENTS C QUIET)

set(_cg_dir ${PROJECT_SOURCE_DIR}/tools/campaign)
add_library(stride_campaign STATIC ${_cg_dir}/campaign.cc)
target_include_directories(stride_campaign PUBLIC ${_cg_dir})
target_link_libraries(stride_campaign PUBLIC stride_experiments stride_simhost nlohmann_json::nlohmann_json
  PRIVATE stride_json_reader stride_json_position stride_warnings)

add_executable(stride-campaign ${_cg_dir}/campaign_main.cc)
target_link_libraries(stride-campaign PRIVATE stride_campaign CLI11::CLI11 nlohmann_json::nlohmann_json stride_warnings)
target_compile_definitions(stride-campaign PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  STRIDE_BUILD_DIR="${CMAKE_BINARY_DIR}")
if(MPI_C_FOUND)
  target_link_libraries(stride-campaign PRIVATE MPI::MPI_C)
  # The C API from C++: OpenMPI would otherwise pull in its deprecated C++ bindings.
  target_compile_definitions(stride-campaign PRIVATE STRIDE_CAMPAIGN_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  message(STATUS "Stride: stride-campaign with MPI (${MPI_C_LIBRARIES})")
else()
  message(STATUS "Stride: stride-campaign WITHOUT MPI (libopenmpi-dev not found): one machine only")
endif()
