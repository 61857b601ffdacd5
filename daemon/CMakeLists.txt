# startrackd: typed settings (config/), calibration manager (calibration/), pipeline and main.
add_subdirectory(config)
add_subdirectory(calibration)
add_subdirectory(pipeline)

# startrack_daemon_service: DDS message conversions, health reports and the service wiring
# (run_service, check_service_config); linked by startrackd only.
add_library(startrack_daemon_service STATIC
  service/messages.cpp
  service/health_report.cpp
  service/site_in_use.cpp
  service/base_attitude_in_use.cpp
  service/path_checks.cpp
  service/instance_lock.cpp
  service/daemon_service.cpp
  service/first_start.cpp
  service/ros2_output.cpp
  service/fixed_pattern_file.cpp
  service/pixel_correction_keeper.cpp
  service/head_fusion.cpp)
target_link_libraries(startrack_daemon_service
  PUBLIC startrack_pipeline startrack_dds startrack_ros2 startrack_calibration_manager startrack_daemon_config
         startrack_systemd startrack_plugins spdlog::spdlog
  PRIVATE startrack_catalog startrack_ident startrack_install_paths startrack_warnings
          startrack_version startrack_fits)

# startrackd: the attitude service executable (options, logging, exit codes), run by
# deploy/startrackd.service.
add_executable(startrackd startrackd.cpp)
target_link_libraries(startrackd PRIVATE startrack_daemon_service CLI11::CLI11
  startrack_install_paths startrack_version startrack_warnings)
