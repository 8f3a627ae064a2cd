# tables/: the model constants, the table specifications (grids, costs) and the
# generated policy blobs that are linked into the firmware binary.
# Depends on nothing (constants) / on tools/dp (blob generation).

add_library(stride_tables_constants INTERFACE)
target_include_directories(stride_tables_constants INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Blob generation and embedding (issue 3) lives in tables/blobs.cmake, included
# from tools/ once stride-dp is defined.
