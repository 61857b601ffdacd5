# integration tests: real processes on loopback
add_subdirectory(fastdds)
add_subdirectory(aravis)
add_subdirectory(daemon)
add_subdirectory(calibrate)
add_subdirectory(solve)
add_subdirectory(cli)
add_subdirectory(ros2)
# The Python module (python/) against the CLI and startrackd, when it is built.
if(TARGET startrack_python)
  add_subdirectory(python)
endif()
