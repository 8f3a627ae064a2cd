# core/: pure computation. No OS calls, no heap after construction, no
# exceptions, no Simbody. Links Eigen and the table constants only.
#
# The core is split into modules (one subfolder each, one owner each), each a
# static library with its own include root include/stride/core/<module>/.
# `stride_core` is the aggregate that drivers/, firmware/ and simhost/ link.

add_library(stride_core INTERFACE)

# stride_core_module(<name> SOURCES ... DEPS ...)
function(stride_core_module name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  set(tgt stride_core_${name})
  if(A_SOURCES)
    add_library(${tgt} STATIC ${A_SOURCES})
    target_include_directories(${tgt} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${tgt} PUBLIC Eigen3::Eigen stride_tables_constants ${A_DEPS}
      PRIVATE stride_core_flags)
  else()
    add_library(${tgt} INTERFACE)
    target_include_directories(${tgt} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${tgt} INTERFACE Eigen3::Eigen stride_tables_constants ${A_DEPS})
  endif()
  target_link_libraries(stride_core INTERFACE ${tgt})
endfunction()

# Modules, in dependency order.
add_subdirectory(common)
add_subdirectory(model)
add_subdirectory(tables)
add_subdirectory(policy)
add_subdirectory(estimation)
add_subdirectory(lowlevel)
add_subdirectory(gait)        # the gait state machine and its step-planner seam
add_subdirectory(dcm)         # the DCM step planner: after gait, whose seam it plugs into
add_subdirectory(supervisor)
