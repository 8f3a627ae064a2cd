# stride-walk-timing: the firmware cycle's compute time while the simulated robot
# walks. Added from tests/bench/firmware (after tools/experiments exists).
find_package(CLI11 CONFIG REQUIRED)
add_executable(stride-walk-timing ${CMAKE_CURRENT_LIST_DIR}/main.cc)
target_link_libraries(stride-walk-timing PRIVATE stride_experiments CLI11::CLI11 stride_warnings)
target_compile_definitions(stride-walk-timing PRIVATE
  STRIDE_FW_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/firmware/config/stride-firmware.json"
  STRIDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
