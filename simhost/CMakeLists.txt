# simhost/: the Simbody robot, its ground and its emulated CAN nodes (see README.md).
# May depend on core/ (robot parameters), drivers/ (protocol, CanBus) and Simbody.

# The bare rigid-body model (issue 5 cross-checks the core's dynamics against it).
add_library(stride_simhost_model STATIC src/robot_model.cc)
target_include_directories(stride_simhost_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(stride_simhost_model SYSTEM PUBLIC ${Simbody_INCLUDE_DIR})
target_link_libraries(stride_simhost_model PUBLIC stride_core_model ${Simbody_LIBRARIES} PRIVATE stride_warnings)
# Anyone including robot_model.h includes Simbody: keep NDEBUG off for them too
# (they should still call stride_simbody_target() to get the guard).
target_compile_options(stride_simhost_model INTERFACE -UNDEBUG)
stride_simbody_target(stride_simhost_model)

# The simulated robot on its ground (contact, actuators, pushes); Simbody-free header.
add_library(stride_simhost_world STATIC src/world.cc src/plant_world.cc)
target_include_directories(stride_simhost_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_simhost_world PUBLIC stride_tables_constants PRIVATE stride_simhost_model stride_core_model stride_warnings)
stride_simbody_target(stride_simhost_world)

# Emulated CAN nodes, bus faults, scenarios, sessions (C++20, no Simbody headers).
find_package(nlohmann_json REQUIRED)
add_library(stride_simhost STATIC src/nodes.cc src/fault_bus.cc src/lockstep_gate.cc src/scenario.cc src/session.cc
  src/plant.cc)
target_include_directories(stride_simhost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stride_simhost PUBLIC stride_simhost_world stride_drivers stride_core_model
  PRIVATE nlohmann_json::nlohmann_json stride_json_reader stride_json_position stride_warnings Eigen3::Eigen)
# Plant profiles (plant.h): the source tree's simhost/plants unless $STRIDE_PLANTS_DIR says otherwise.
target_compile_definitions(stride_simhost PRIVATE STRIDE_PLANTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plants")
