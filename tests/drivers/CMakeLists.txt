# tests/drivers: codec, buses, the node-side state machine, bus load, DBC, and the vcan lockstep test.
add_library(stride_test_echo_nodes STATIC support/echo_nodes.cc)
target_include_directories(stride_test_echo_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(stride_test_echo_nodes PUBLIC stride_drivers PRIVATE stride_warnings)

stride_add_gtest(drivers_protocol_test LABELS unit SOURCES protocol_test.cc LIBS stride_drivers_proto)
stride_add_gtest(drivers_buses_test LABELS unit SOURCES buses_test.cc LIBS stride_drivers)

# The lockstep scenario program (master + node processes) and its tests.
add_executable(stride-can-lockstep can_lockstep.cc)
target_link_libraries(stride-can-lockstep PRIVATE stride_test_echo_nodes stride_drivers stride_firmware_lib stride_warnings)
if(STRIDE_WITH_SIMULATOR)
  # The simulator's node emulation (simhost/nodes.h) on a Simbody World serves the nodes.
  target_compile_definitions(stride-can-lockstep PRIVATE STRIDE_LOCKSTEP_SIMHOST=1)
  target_link_libraries(stride-can-lockstep PRIVATE stride_simhost)
endif()

add_test(NAME drivers_lockstep_vbus
  COMMAND stride-can-lockstep run --kind vbus --cycles 120 --prefix ctest-lockstep --nodes echo
          --log ${CMAKE_CURRENT_BINARY_DIR}/lockstep-vbus-echo.log)
set_tests_properties(drivers_lockstep_vbus PROPERTIES LABELS integration TIMEOUT 120)

# SocketCAN unit tests: run only inside user-mode Linux (by the vcan test below).
add_executable(drivers_socketcan_test socketcan_test.cc)
target_link_libraries(drivers_socketcan_test PRIVATE stride_test_support GTest::gtest GTest::gtest_main
  stride_drivers stride_warnings)

# The vcan test: real SocketCAN inside UML vs the user-space virtual bus: the real
# stride-firmware + stride-sim pair (the driver-level test master when they are not built).
# Skipped (exit 77, reason printed) only where user-mode Linux cannot start.
if(STRIDE_WITH_SIMULATOR)
  add_test(NAME drivers_vcan_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_lockstep.sh firmware ${PROJECT_SOURCE_DIR}/tools/uml/stride-uml-run
            ${PROJECT_SOURCE_DIR}/tests/simhost/run_pair.sh $<TARGET_FILE:stride-sim> $<TARGET_FILE:stride-firmware>
            ${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json
            ${PROJECT_SOURCE_DIR}/simhost/scenarios/pair_determinism.json
            $<TARGET_FILE:drivers_socketcan_test> ${CMAKE_CURRENT_BINARY_DIR}/vcan)
else()
  add_test(NAME drivers_vcan_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_lockstep.sh testmaster ${PROJECT_SOURCE_DIR}/tools/uml/stride-uml-run
            $<TARGET_FILE:stride-can-lockstep> $<TARGET_FILE:drivers_socketcan_test>
            ${CMAKE_CURRENT_BINARY_DIR}/vcan)
endif()
set_tests_properties(drivers_vcan_lockstep PROPERTIES LABELS vcan TIMEOUT 600 SKIP_RETURN_CODE 77)

stride_add_gtest(drivers_config_test LABELS unit SOURCES config_test.cc LIBS stride_drivers_config)
target_compile_definitions(drivers_config_test PRIVATE STRIDE_DBC_PATH="${PROJECT_SOURCE_DIR}/drivers/stride.dbc")

# stride-busload on the default map must pass its 50 % limit.
add_test(NAME drivers_busload_default_map COMMAND stride-busload --limit 50)
set_tests_properties(drivers_busload_default_map PROPERTIES LABELS unit)

stride_add_gtest(drivers_drive_node_test LABELS unit SOURCES drive_node_test.cc LIBS stride_drivers_proto)
stride_add_gtest(drivers_can_master_test LABELS unit SOURCES can_master_test.cc LIBS stride_test_echo_nodes stride_firmware_lib)
# The ASan stage builds only `stride_unit_tests`: the tool this unit test runs must be in it.
add_dependencies(stride_unit_tests stride-busload)

stride_add_gtest(drivers_json_position_test LABELS unit SOURCES json_position_test.cc LIBS stride_json_position)
stride_add_gtest(drivers_json_reader_test LABELS unit SOURCES json_reader_test.cc LIBS stride_json_reader)
