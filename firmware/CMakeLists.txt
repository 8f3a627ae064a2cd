# firmware/: the deployed 400 Hz program (issue 8). See README.md.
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
  src/can_robot_io.cc
  src/tables_check.cc)
target_include_directories(stride_firmware_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_firmware_lib
  PUBLIC stride_core_supervisor stride_core_common stride_core_gait stride_core_dcm stride_drivers_proto Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json stride_json_position stride_warnings)
target_compile_options(stride_firmware_lib PRIVATE -Werror)

# The stand controller over the core's estimator, standing policies and low
# level, as soon as those modules exist (issues 4 and 5).
if(TARGET stride_core_lowlevel AND TARGET stride_core_estimation AND TARGET stride_core_policy
   AND EXISTS ${PROJECT_SOURCE_DIR}/core/lowlevel/include/stride/core/lowlevel/controller.h)
  add_library(stride_firmware_core STATIC src/core_stand.cc src/core_walk.cc)
  target_link_libraries(stride_firmware_core PUBLIC stride_firmware_lib stride_core_lowlevel
    stride_core_estimation stride_core_policy stride_core_model PRIVATE stride_warnings)
  target_compile_options(stride_firmware_core PRIVATE -Werror)
  target_compile_definitions(stride_firmware_core PUBLIC STRIDE_FIRMWARE_HAVE_CORE=1)
  # The embedded policy tables (issue 3) for preflight's table check and the standing policies.
  if(TARGET stride_tables_blobs AND EXISTS ${PROJECT_SOURCE_DIR}/core/policy/src/policy_tables.cc)
    target_sources(stride_firmware_core PRIVATE src/core_tables.cc)
    target_link_libraries(stride_firmware_core PUBLIC stride_tables_blobs)
    target_compile_definitions(stride_firmware_core PUBLIC STRIDE_FIRMWARE_HAVE_TABLES=1)
  endif()
endif()

# The bus factory needs the drivers' CanBus implementations (issue 7); they
# land as separate targets.
add_library(stride_firmware_buses STATIC src/bus_factory.cc)
target_link_libraries(stride_firmware_buses PUBLIC stride_firmware_lib PRIVATE stride_warnings)
foreach(t stride_drivers_socketcan stride_drivers_vbus stride_drivers_virtual stride_drivers)
  if(TARGET ${t})
    target_link_libraries(stride_firmware_buses PUBLIC ${t})
    string(TOUPPER ${t} _def)
    target_compile_definitions(stride_firmware_buses PRIVATE HAVE_${_def}=1)
  endif()
endforeach()

add_executable(stride-firmware src/main.cc)
target_link_libraries(stride-firmware PRIVATE stride_firmware_buses stride_firmware_lib stride_warnings)
target_link_libraries(stride-firmware PRIVATE CLI11::CLI11)
if(TARGET stride_firmware_core)
  target_link_libraries(stride-firmware PRIVATE stride_firmware_core)
endif()

# stride-ctl and stride-jitter live in tools/ but are built with the firmware
# they talk to (tools/CMakeLists.txt does not add subfolders on its own).
add_subdirectory(${PROJECT_SOURCE_DIR}/tools/ctl ${CMAKE_BINARY_DIR}/tools/ctl)
add_subdirectory(${PROJECT_SOURCE_DIR}/tools/jitter ${CMAKE_BINARY_DIR}/tools/jitter)

# Install: the program, its default configuration and the systemd unit.
install(TARGETS stride-firmware stride-ctl RUNTIME DESTINATION bin)
install(FILES config/stride-firmware.json DESTINATION etc/stride)
install(FILES deploy/stride-firmware.service deploy/stride-can.service DESTINATION lib/systemd/system)
install(FILES README.md DESTINATION share/doc/stride/firmware)
