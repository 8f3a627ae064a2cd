# tools/: see README.md in this folder.
add_subdirectory(dp)       # stride-dp, the DP generator (issue 3); also embeds the tables
add_subdirectory(pointmass) # stride_pointmass, the point-mass walker on the core gait
