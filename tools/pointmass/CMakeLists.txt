# stride_pointmass: the point-mass walker (LIPM CoM + point feet) stepped by the core
# gait and the ICS coordinator. Used by stride-pointmass, the walker tests and the
# policy bench. Host code (std::vector logs), not the control path.
add_library(stride_pointmass STATIC src/walker.cc)
target_include_directories(stride_pointmass PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_pointmass PUBLIC stride_core_gait stride_core_policy PRIVATE stride_warnings)
