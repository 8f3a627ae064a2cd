# tools/: the host tools and apps, one folder each (see README.md). Added after
# firmware/ and simhost/, whose targets they link. tools/dp, the table generator,
# is added early from the top-level CMakeLists.txt (the core embeds its tables).
find_package(CLI11 CONFIG REQUIRED)

add_subdirectory(pointmass)    # stride_pointmass: the point-mass walker on the core gait
add_subdirectory(ctl)          # stride-ctl: operator commands over the control socket
add_subdirectory(busload)      # stride-busload, stride-dbc
if(STRIDE_WITH_SIMULATOR)
  add_subdirectory(sim)          # stride-sim and the in-process lockstep harness
  add_subdirectory(jitter)       # stride-jitter: the firmware loop's timing beside cyclictest
  add_subdirectory(experiments)  # stride-experiment, stride-demo, stride-pointmass
  add_subdirectory(walk-timing)  # stride-walk-timing
  add_subdirectory(campaign)     # stride-campaign: seeded success-rate campaigns (after experiments: its runner)
endif()
