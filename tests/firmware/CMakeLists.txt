set(_fw_cfg STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json")

stride_add_gtest(firmware_config_test LABELS unit SOURCES config_test.cc
  LIBS stride_firmware_lib stride_drivers_proto)
target_compile_definitions(firmware_config_test PRIVATE ${_fw_cfg})

stride_add_gtest(firmware_infra_test LABELS unit SOURCES infra_test.cc LIBS stride_firmware_lib)

stride_add_gtest(firmware_cycle_test LABELS unit SOURCES cycle_test.cc LIBS stride_firmware_lib stride_drivers)
target_compile_definitions(firmware_cycle_test PRIVATE ${_fw_cfg})

stride_add_gtest(firmware_lockstep_test LABELS unit SOURCES lockstep_test.cc LIBS stride_firmware_lib stride_drivers)
target_compile_definitions(firmware_lockstep_test PRIVATE ${_fw_cfg})

if(TARGET stride_firmware_core)
  stride_add_gtest(firmware_core_stand_test LABELS unit SOURCES core_stand_test.cc
    LIBS stride_firmware_core stride_drivers)
  target_compile_definitions(firmware_core_stand_test PRIVATE ${_fw_cfg})
endif()

# Supervisor causes through the simulator's fault injection (simhost, issue 6).
if(TARGET stride_firmware_core AND TARGET stride_simhost)
  stride_add_gtest(firmware_sim_faults_test LABELS integration SOURCES sim_faults_test.cc
    LIBS stride_firmware_core stride_simhost stride_drivers TIMEOUT 600)
  target_compile_definitions(firmware_sim_faults_test PRIVATE ${_fw_cfg})
endif()

# stride-firmware + stride-sim as two processes over the user-space virtual bus (lockstep).
if(TARGET stride-sim AND TARGET stride-firmware)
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
