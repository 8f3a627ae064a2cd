# firmware/: the deployed 400 Hz program. See README.md.
# stride_firmware_lib: everything but main(), so that tests, stride-jitter and
# the simulator-in-process demo link the real cycle code.

find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(stride_firmware_lib STATIC
  src/commands.cc
  src/config.cc
  src/controllers.cc
  src/cycle.cc
  src/log.cc
  src/control_socket.cc
  src/rt.cc
  src/can_robot_io.cc)
target_include_directories(stride_firmware_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_firmware_lib
  PUBLIC stride_core_supervisor stride_core_common stride_core_gait stride_core_dcm stride_core_policy stride_drivers_proto Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json stride_json_reader stride_json_position stride_warnings)
target_compile_options(stride_firmware_lib PRIVATE -Werror)

# The mode controllers over the core (estimator, policies, low level), the
# embedded policy tables, and the assembly of the whole firmware (assembly.h).
add_library(stride_firmware_core STATIC src/core_stand.cc src/core_walk.cc src/core_tables.cc src/assembly.cc)
target_link_libraries(stride_firmware_core PUBLIC stride_firmware_lib stride_core_lowlevel
  stride_core_estimation stride_core_policy stride_core_model stride_tables_blobs PRIVATE stride_warnings)
target_compile_options(stride_firmware_core PRIVATE -Werror)

# The buses a configuration names (SocketCAN, the user-space virtual bus).
add_library(stride_firmware_buses STATIC src/bus_factory.cc)
target_link_libraries(stride_firmware_buses PUBLIC stride_firmware_lib stride_drivers PRIVATE stride_warnings)

# Test and measuring code around the firmware, not part of the deployed program:
# a fake robot on in-process CAN, the walk recorder and replay, the compute floor.
add_library(stride_firmware_testing INTERFACE)
target_include_directories(stride_firmware_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/testing/include)
target_link_libraries(stride_firmware_testing INTERFACE stride_firmware_core stride_drivers)

add_executable(stride-firmware src/main.cc)
target_link_libraries(stride-firmware PRIVATE stride_firmware_core stride_firmware_buses CLI11::CLI11 stride_warnings)

# The configuration reference of firmware/README.md, from the loader's declaration tables.
add_executable(stride-config-reference src/config_reference_main.cc)
target_link_libraries(stride-config-reference PRIVATE stride_firmware_lib stride_warnings)

# Install: the program, its default configuration and the systemd unit.
install(TARGETS stride-firmware RUNTIME DESTINATION bin)
install(FILES config/stride-firmware.json DESTINATION etc/stride)
install(FILES deploy/stride-firmware.service deploy/stride-can.service DESTINATION lib/systemd/system)
install(FILES README.md DESTINATION share/doc/stride/firmware)
