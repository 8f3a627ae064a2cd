# tools/dp: the DP generator. `stride_dp` is the solver library (tests and other
# tools build tables in-process with it); `stride-dp` is the command line.
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(stride_dp STATIC
  src/spec.cc src/owned_table.cc src/stance.cc src/swing_stand.cc src/lq.cc src/build.cc src/blob_writer.cc)
target_include_directories(stride_dp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_dp PUBLIC stride_core_tables stride_tables_constants Eigen3::Eigen Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json stride_json_reader stride_warnings)
# The solver loops are the build's hot path: optimise them in every build type
# (the ASan build never runs them for the default set: it takes tables from the cache).
target_compile_options(stride_dp PRIVATE -O2)

add_executable(stride-dp src/main.cc)
target_link_libraries(stride-dp PRIVATE stride_dp nlohmann_json::nlohmann_json stride_warnings)
target_link_libraries(stride-dp PRIVATE CLI11::CLI11)
target_compile_definitions(stride-dp PRIVATE STRIDE_DP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Generate and embed the default table set (tables/blobs.cmake).
include(${PROJECT_SOURCE_DIR}/tables/blobs.cmake)
