# tests/experiments: the experiment runner (tools/experiments) and smoke tests of
# the runners at reduced size.

stride_add_gtest(experiments_runner_test LABELS integration SOURCES runner_test.cc LIBS stride_experiments
  TIMEOUT 600)
target_compile_definitions(experiments_runner_test PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Determinism of the walk controller: a recorded walk replayed bit for bit (walk_replay.h).
stride_add_gtest(experiments_replay_test LABELS integration SOURCES replay_test.cc
  LIBS stride_experiments stride_firmware_testing TIMEOUT 600)
target_compile_definitions(experiments_replay_test PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Top speed: five 15 s walks switched from 0.56 to v_des 1.1 at seeded instants over a gait cycle (~4 s).
stride_add_gtest(experiments_top_speed_test LABELS slow SOURCES top_speed_test.cc LIBS stride_experiments
  TIMEOUT 600)
target_compile_definitions(experiments_top_speed_test PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Python runners at reduced size, on this build's binaries (slow: several simulations).
find_program(STRIDE_SYSTEM_PYTHON /usr/bin/python3)
if(STRIDE_SYSTEM_PYTHON)
  add_test(NAME experiments_stand_balance_smoke
    COMMAND ${STRIDE_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/experiments/stand_balance
            --max 20 --step 10 --tol 5 --duration 3 --out ${CMAKE_BINARY_DIR}/experiments-smoke/stand_balance)
  add_test(NAME experiments_pointmass_smoke
    COMMAND ${STRIDE_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/experiments/walking from_rest --backend pointmass)
  # The robot walking runners: from rest (Fig. 2) and a 2 x 1 push sweep at 16 N s resolution.
  add_test(NAME experiments_walking_smoke
    COMMAND ${STRIDE_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/experiments/walking from_rest)
  add_test(NAME experiments_push_sweep_smoke
    COMMAND ${STRIDE_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/experiments/push_sweep --directions 2
            --timings 0.2 --tol 16 --out ${CMAKE_BINARY_DIR}/experiments-smoke/push_sweep)
  set_tests_properties(experiments_stand_balance_smoke experiments_pointmass_smoke experiments_walking_smoke
                       experiments_push_sweep_smoke PROPERTIES
    LABELS "slow" TIMEOUT 900
    ENVIRONMENT "STRIDE_BUILD=${CMAKE_BINARY_DIR};STRIDE_EXPERIMENTS_OUT=${CMAKE_BINARY_DIR}/experiments-smoke")
endif()
# The controlled stop into stand: a fault past its hold bound that allows standing, while walking.
stride_add_gtest(experiments_controlled_stop_test LABELS integration SOURCES controlled_stop_test.cc
  LIBS stride_experiments TIMEOUT 600)
target_compile_definitions(experiments_controlled_stop_test PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The estimator against ground truth while walking on the realistic plant (issue 17).
stride_add_gtest(experiments_estimator_realistic_test LABELS integration SOURCES estimator_realistic_test.cc
  LIBS stride_experiments TIMEOUT 600)
target_compile_definitions(experiments_estimator_realistic_test PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
