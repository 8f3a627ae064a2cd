# tools/sim: the in-process lockstep harness (simhost's session + the firmware's CAN
# master in one process) and stride-sim, the simulator process (serves the nodes over
# virtual buses / SocketCAN, or runs the harness with --bus inprocess).
add_library(stride_sim_inprocess STATIC src/inprocess.cc src/stand_pd.cc)
target_include_directories(stride_sim_inprocess PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_sim_inprocess PUBLIC stride_simhost stride_firmware_lib stride_drivers
  PRIVATE stride_core_model stride_tables_constants stride_warnings)

add_executable(stride-sim src/stride_sim_main.cc)
target_link_libraries(stride-sim PRIVATE stride_sim_inprocess stride_simhost stride_drivers_config CLI11::CLI11
  stride_warnings)
