# simhost tests (issue 6). Every target here includes Simbody: SIMBODY.
stride_add_gtest(simhost_robot_model_test LABELS unit SIMBODY
  SOURCES robot_model_test.cc LIBS stride_simhost_model)
stride_add_gtest(simhost_world_test LABELS unit
  SOURCES world_test.cc LIBS stride_simhost_world stride_core_model)
stride_add_gtest(simhost_session_test LABELS integration
  SOURCES session_test.cc LIBS stride_sim_inprocess)
stride_add_gtest(simhost_scenario_test LABELS unit
  SOURCES scenario_test.cc LIBS stride_simhost)
target_compile_definitions(simhost_scenario_test PRIVATE STRIDE_SIMHOST_SCENARIOS="${PROJECT_SOURCE_DIR}/simhost/scenarios")
stride_add_gtest(simhost_nodes_test LABELS unit
  SOURCES nodes_test.cc LIBS stride_simhost stride_drivers)
# stride-sim -> log -> tools/simlog -> tools/render, end to end (Debian python3 + numpy + matplotlib).
add_test(NAME simhost_render_smoke
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/render_smoke.sh $<TARGET_FILE:stride-sim> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/render_smoke)
set_tests_properties(simhost_render_smoke PROPERTIES LABELS integration TIMEOUT 300)
# The firmware + simulator pair, two processes over the virtual bus, in lockstep: two runs of
# the same scenario give bitwise identical logs (run_pair.sh is also used by the vcan test).
add_test(NAME simhost_pair_determinism
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pair_determinism.sh $<TARGET_FILE:stride-sim> $<TARGET_FILE:stride-firmware>
          ${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json
          ${PROJECT_SOURCE_DIR}/simhost/scenarios/pair_determinism.json ${CMAKE_CURRENT_BINARY_DIR}/pair_determinism)
set_tests_properties(simhost_pair_determinism PROPERTIES LABELS integration TIMEOUT 300)
# Real-time mode: stride-sim paced to the wall clock, stride-firmware's real-time loop the
# time master; the robot stands (no wall-clock assertion).
add_test(NAME simhost_realtime_stand
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/realtime_stand.sh $<TARGET_FILE:stride-sim> $<TARGET_FILE:stride-firmware>
          ${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json ${CMAKE_CURRENT_BINARY_DIR}/realtime_stand)
set_tests_properties(simhost_realtime_stand PROPERTIES LABELS integration TIMEOUT 120)
# The world with the default configuration / the ideal plant against a trajectory
# recorded before the plant existed (bitwise).
stride_add_gtest(simhost_world_golden_test LABELS unit
  SOURCES world_golden_test.cc LIBS stride_simhost_world stride_core_model)
target_compile_definitions(simhost_world_golden_test PRIVATE
  STRIDE_WORLD_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/data/world_golden.bin")
# The world side of the plant: body, rigid feet, ground, contact laws, friction, stops.
stride_add_gtest(simhost_world_plant_test LABELS unit
  SOURCES world_plant_test.cc LIBS stride_simhost_world stride_core_model)
find_package(nlohmann_json 3 REQUIRED)
# The plant: profiles and their errors; sensors, drive servo and the CAN layer
# measured from the frames the nodes send.
stride_add_gtest(simhost_plant_test LABELS unit
  SOURCES plant_test.cc LIBS stride_simhost nlohmann_json::nlohmann_json)
target_compile_definitions(simhost_plant_test PRIVATE STRIDE_PLANTS_DIR="${PROJECT_SOURCE_DIR}/simhost/plants"
  STRIDE_SIMHOST_README="${PROJECT_SOURCE_DIR}/simhost/README.md")
stride_add_gtest(simhost_sensors_test LABELS unit
  SOURCES sensors_test.cc LIBS stride_simhost stride_drivers)
stride_add_gtest(simhost_plant_session_test LABELS integration
  SOURCES plant_session_test.cc LIBS stride_sim_inprocess nlohmann_json::nlohmann_json)
# The ideal plant while walking, the firmware + simulator pair: bit for bit no plant.
add_test(NAME simhost_plant_ideal_pair
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plant_ideal_pair.sh $<TARGET_FILE:stride-sim> $<TARGET_FILE:stride-firmware>
          ${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json
          ${PROJECT_SOURCE_DIR}/simhost/scenarios/walk_push_phase.json ${CMAKE_CURRENT_BINARY_DIR}/plant_ideal_pair 6)
set_tests_properties(simhost_plant_ideal_pair PROPERTIES LABELS integration TIMEOUT 300)
