# adapters/ros2: startrack on the wire as ROS 2 sees it, with no ROS installed: the ROS 2
# message types of idl/ros2 (rosidl_generator_dds_idl's form, sources in idl/ros2/README.md)
# on the Cyclone DDS C API, with ROS 2's topic naming ("rt" + the ROS name) and QoS profiles.
#
# The C types come from idlc at build time, into this build folder as
# <package>/msg/dds_/<Name>_.{c,h} (include them as "sensor_msgs/msg/dds_/Imu_.h").
set(_ros2_idl ${PROJECT_SOURCE_DIR}/idl/ros2)
idlc_generate(TARGET startrack_ros2_types
  BASE_DIR ${_ros2_idl}
  INCLUDES ${_ros2_idl}
  DEFAULT_EXTENSIBILITY final
  FILES
    ${_ros2_idl}/builtin_interfaces/msg/dds_/Time_.idl
    ${_ros2_idl}/std_msgs/msg/dds_/Header_.idl
    ${_ros2_idl}/geometry_msgs/msg/dds_/Quaternion_.idl
    ${_ros2_idl}/geometry_msgs/msg/dds_/Vector3_.idl
    ${_ros2_idl}/sensor_msgs/msg/dds_/Imu_.idl
    ${_ros2_idl}/diagnostic_msgs/msg/dds_/KeyValue_.idl
    ${_ros2_idl}/diagnostic_msgs/msg/dds_/DiagnosticStatus_.idl
    ${_ros2_idl}/diagnostic_msgs/msg/dds_/DiagnosticArray_.idl)

# startrack_ros2_names: ROS 2 name rules alone (no DDS), for the daemon's settings.
add_library(startrack_ros2_names STATIC ros_names.cpp)
target_link_libraries(startrack_ros2_names PRIVATE startrack_warnings)

# startrack_ros2: QoS profiles and the Imu / DiagnosticArray writers.
add_library(startrack_ros2 STATIC ros2_writers.cpp)
target_link_libraries(startrack_ros2
  PUBLIC startrack_ros2_names startrack_dds CycloneDDS::ddsc
  PRIVATE startrack_ros2_types startrack_warnings)
target_include_directories(startrack_ros2 PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(startrack_ros2 startrack_ros2_types_generate)
