# startrackd's ROS 2 output seen by a ROS 2 stack's own DDS (label integration):
# - fastdds_imu_subscriber: an independent Fast DDS 2.9 subscriber whose types fastddsgen
#   generates at build time from the in-tree ROS 2 message definitions (idl/ros2);
# - integration_daemon_ros2: it receives rt/<ns>/imu from startrackd on loopback, field for
#   field consistent with the native Attitude; and with ros2.enabled false no rt/ topic.
# Needs fastddsgen and Fast DDS (scripts/debian-packages.txt; CI has them): without them
# this folder is skipped at configure time, with a message.
find_program(STARTRACK_FASTDDSGEN fastddsgen)
find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
if(NOT STARTRACK_FASTDDSGEN OR NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
  message(STATUS "tests/integration/ros2: skipped (fastddsgen: '${STARTRACK_FASTDDSGEN}', "
                 "fastrtps found: '${fastrtps_FOUND}', fastcdr found: '${fastcdr_FOUND}'; "
                 "install fastddsgen libfastrtps-dev)")
  return()
endif()

# sensor_msgs/Imu and what it includes. No -typeros2: the .idl already carries the rmw names
# (fastddsgen's -typeros2 would add a second dds_ and underscore).
set(_idl_root ${PROJECT_SOURCE_DIR}/idl/ros2)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds_ros2_gen)
set(_types builtin_interfaces/Time std_msgs/Header geometry_msgs/Quaternion
           geometry_msgs/Vector3 sensor_msgs/Imu)
set(_gen_sources)
set(_idl_files)
foreach(type ${_types})
  get_filename_component(package ${type} DIRECTORY)
  get_filename_component(name ${type} NAME)
  list(APPEND _gen_sources ${_gen}/flat/${name}_.cxx ${_gen}/flat/${name}_PubSubTypes.cxx)
  list(APPEND _idl_files ${_idl_root}/${package}/msg/dds_/${name}_.idl)
endforeach()
string(REPLACE ";" "," _types_arg "${_types}")
add_custom_command(
  OUTPUT ${_gen_sources}
  COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${STARTRACK_FASTDDSGEN} -DIDL_ROOT=${_idl_root}
          -DIDL=${_idl_root}/sensor_msgs/msg/dds_/Imu_.idl -DOUT=${_gen} "-DTYPES=${_types_arg}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/fastddsgen_tree.cmake
  DEPENDS ${_idl_files} ${CMAKE_CURRENT_SOURCE_DIR}/fastddsgen_tree.cmake
  COMMENT "fastddsgen idl/ros2 sensor_msgs/Imu (Fast DDS types for the ROS 2 wire test)"
  VERBATIM)
# Generated code: compiled without startrack's warnings.
add_library(startrack_fastdds_ros2_types STATIC ${_gen_sources})
target_include_directories(startrack_fastdds_ros2_types SYSTEM PUBLIC ${_gen}/flat ${_gen}/tree)
target_link_libraries(startrack_fastdds_ros2_types PUBLIC fastrtps fastcdr)

# The independent subscriber: standalone, usable against any startrackd.
add_executable(fastdds_imu_subscriber fastdds_imu_subscriber.cpp)
target_link_libraries(fastdds_imu_subscriber PRIVATE startrack_fastdds_ros2_types
                      nlohmann_json::nlohmann_json startrack_warnings)

startrack_add_test(NAME integration_daemon_ros2 LABEL integration
  SOURCES ros2_wire_test.cpp
  LIBS startrack_dds startrack_attitude nlohmann_json::nlohmann_json
  FIXTURES "catalog_file;wide_database" TIMEOUT 300)
target_compile_definitions(integration_daemon_ros2 PRIVATE
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>"
  FASTDDS_IMU_SUBSCRIBER="$<TARGET_FILE:fastdds_imu_subscriber>")
add_dependencies(integration_daemon_ros2 startrackd fastdds_imu_subscriber)
