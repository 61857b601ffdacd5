# daemon/service: the site in use (ShipPosition aged by its own time stamp)
startrack_add_test(NAME unit_daemon_site_in_use LABEL unit TIMEOUT 60
  SOURCES site_in_use_test.cpp LIBS startrack_daemon_service)
# daemon/service: `startrackd --prepare` (first start's catalog and pattern database)
startrack_add_test(NAME unit_daemon_first_start LABEL unit TIMEOUT 60
  SOURCES first_start_test.cpp LIBS startrack_daemon_service)

# daemon/service: the ROS 2 values of a processed frame and of a health report
startrack_add_test(NAME unit_daemon_ros2_output LABEL unit TIMEOUT 60
  SOURCES ros2_output_test.cpp LIBS startrack_daemon_service)

# daemon/service: SensorHealth's per-stage latency percentiles (bounded window)
startrack_add_test(NAME unit_daemon_health_report LABEL unit TIMEOUT 60
  SOURCES health_report_test.cpp LIBS startrack_daemon_service)
# daemon/service: the learned fixed-pattern map's file (atomic write, checksum, damage named)
startrack_add_test(NAME unit_daemon_fixed_pattern_file LABEL unit TIMEOUT 60
  SOURCES fixed_pattern_file_test.cpp LIBS startrack_daemon_service)
# daemon/service: the fused sample of several heads (its local level; the INS's rate aligns
# frames taken at different instants)
startrack_add_test(NAME unit_daemon_head_fusion LABEL unit TIMEOUT 60
  SOURCES head_fusion_test.cpp LIBS startrack_daemon_service)
