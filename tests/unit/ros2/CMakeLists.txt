# Unit tests of adapters/ros2: ROS 2 name rules, ROS time, and the Imu / DiagnosticArray
# writers read back in-process (Cyclone, loopback) with the generated ROS 2 C types (their
# headers through startrack_ros2, their descriptors compiled into it).
startrack_add_test(NAME unit_ros2 LABEL unit TIMEOUT 60
  SOURCES ros_names_test.cpp ros2_writers_test.cpp
  LIBS startrack_ros2)
