# drivers/: the CAN protocol, the CanBus implementations and the node drivers.
# See README.md. Depends on core/ (status codes) only; the JSON loader and the
# tools link nlohmann_json (not RT code).

# stride_drivers_proto: the pure codec (no OS calls). Built like the core:
# no exceptions, no RTTI, warnings are errors, so that firmware and fuzzers can
# link it anywhere.
add_library(stride_drivers_proto STATIC src/protocol.cc src/drive_node.cc)
target_include_directories(stride_drivers_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_drivers_proto PUBLIC stride_core_common stride_core_model PRIVATE stride_core_flags)

# stride_drivers: buses and node drivers (Linux system calls; no exceptions on
# the RT paths, which are all noexcept).
add_library(stride_drivers STATIC
  src/can_bus.cc
  src/frame_timing.cc
  src/inprocess_bus.cc
  src/virtual_bus.cc
  src/socketcan_bus.cc)
target_include_directories(stride_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_drivers PUBLIC stride_drivers_proto stride_core_common Threads::Threads
  PRIVATE stride_warnings)
target_compile_options(stride_drivers PRIVATE -Werror)

# stride_json_position: JSON pointer -> line/column for error messages, shared by every
# JSON reader (firmware configuration, simhost scenarios); std only.
add_library(stride_json_position STATIC src/json_position.cc)
target_include_directories(stride_json_position PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_json_position PRIVATE stride_warnings)
target_compile_options(stride_json_position PRIVATE -Werror)

find_package(nlohmann_json REQUIRED)

# stride_json_reader: the strict JSON reader of every host-side input file (typed,
# range-checked fields, unknown keys refused, declaration tables, errors with
# file:line:column and JSON pointer). Not RT code; the core does not see it.
add_library(stride_json_reader STATIC src/json_reader.cc)
target_include_directories(stride_json_reader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_json_reader PUBLIC nlohmann_json::nlohmann_json PRIVATE stride_json_position stride_warnings)
target_compile_options(stride_json_reader PRIVATE -Werror)

# stride_drivers_config: JSON bus map, worst-case bus load, DBC generation (not RT).
add_library(stride_drivers_config STATIC src/bus_map_io.cc src/busload.cc src/dbc.cc)
target_link_libraries(stride_drivers_config PUBLIC stride_drivers nlohmann_json::nlohmann_json
  PRIVATE stride_json_reader stride_warnings)
target_compile_definitions(stride_drivers_config PRIVATE STRIDE_DRIVERS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
