# stride-ctl: operator commands to a running stride-firmware over its control socket.
add_executable(stride-ctl main.cc)
target_link_libraries(stride-ctl PRIVATE stride_firmware_lib CLI11::CLI11 stride_warnings)
install(TARGETS stride-ctl RUNTIME DESTINATION bin)
