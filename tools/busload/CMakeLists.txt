# tools/busload: stride-busload (worst-case bus load from the node-to-bus map)
# and stride-dbc (the protocol's DBC file). See README.md.
add_executable(stride-busload stride_busload.cc)
target_link_libraries(stride-busload PRIVATE stride_drivers_config stride_warnings)
add_executable(stride-dbc stride_dbc.cc)
target_link_libraries(stride-dbc PRIVATE stride_drivers_config stride_warnings)
