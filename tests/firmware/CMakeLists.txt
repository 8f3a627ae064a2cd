set(_fw_cfg STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")

stride_add_gtest(firmware_config_test LABELS unit SOURCES config_test.cc
  LIBS stride_firmware_lib stride_drivers_proto)
target_compile_definitions(firmware_config_test PRIVATE ${_fw_cfg}
  STRIDE_FW_README="${PROJECT_SOURCE_DIR}/firmware/README.md")

stride_add_gtest(firmware_infra_test LABELS unit SOURCES infra_test.cc LIBS stride_firmware_lib)

stride_add_gtest(firmware_cycle_test LABELS unit SOURCES cycle_test.cc LIBS stride_firmware_testing)
target_compile_definitions(firmware_cycle_test PRIVATE ${_fw_cfg})

stride_add_gtest(firmware_lockstep_test LABELS unit SOURCES lockstep_test.cc LIBS stride_firmware_testing)
target_compile_definitions(firmware_lockstep_test PRIVATE ${_fw_cfg})

stride_add_gtest(firmware_core_stand_test LABELS unit SOURCES core_stand_test.cc LIBS stride_firmware_testing)
target_compile_definitions(firmware_core_stand_test PRIVATE ${_fw_cfg})

if(STRIDE_WITH_SIMULATOR)
  # Supervisor causes through the simulator's fault injection.
  stride_add_gtest(firmware_sim_faults_test LABELS integration SOURCES sim_faults_test.cc
    LIBS stride_firmware_core stride_simhost stride_drivers TIMEOUT 600)
  target_compile_definitions(firmware_sim_faults_test PRIVATE ${_fw_cfg})
  # The firmware stack walking the simulated robot: no heap in 10,000 cycles (also in the ASan stage).
  stride_add_gtest(firmware_alloc_sim_test LABELS unit SOURCES alloc_sim_test.cc
    LIBS stride_firmware_core stride_simhost stride_drivers TIMEOUT 600)
  target_compile_definitions(firmware_alloc_sim_test PRIVATE ${_fw_cfg})

  # stride-firmware + stride-sim as two processes over the user-space virtual bus (lockstep).
  add_test(NAME firmware_two_process_test
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_process_test.sh $<TARGET_FILE:stride-sim> $<TARGET_FILE:stride-firmware>
            ${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json)
  set_tests_properties(firmware_two_process_test PROPERTIES LABELS integration TIMEOUT 120)
endif()

# The graded fault responses (firmware/README.md, "Fault responses"), one test per row.
if(TARGET stride_firmware_core AND TARGET stride_simhost)
  stride_add_gtest(firmware_graded_faults_test LABELS integration SOURCES graded_faults_test.cc
    LIBS stride_firmware_core stride_simhost stride_drivers TIMEOUT 600)
  target_compile_definitions(firmware_graded_faults_test PRIVATE ${_fw_cfg})
endif()
