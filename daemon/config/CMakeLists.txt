# startrack_daemon_config: startrackd's typed settings, validated from one YAML document
# (docs/operations.md is the reference of every key); solver.* through core/solve's table.
add_library(startrack_daemon_config STATIC settings.cpp)
target_link_libraries(startrack_daemon_config
  PUBLIC startrack_calib startrack_astro startrack_solve yaml-cpp
  PRIVATE startrack_install_paths startrack_config startrack_ros2_names startrack_plugins startrack_calib_fit startrack_warnings)
