# Runs fastddsgen on one ROS 2 .idl of idl/ros2 (which pulls in the files it includes) into
# OUT/flat, then copies each generated header to OUT/tree/<package>/msg/dds_/, where the
# generated #include "std_msgs/msg/dds_/Header_.h" lines look for them.
#   cmake -DFASTDDSGEN=... -DIDL_ROOT=... -DIDL=... -DOUT=... -DTYPES=pkg/Name,pkg/Name -P this
file(REMOVE_RECURSE ${OUT}/flat)
file(MAKE_DIRECTORY ${OUT}/flat)
execute_process(
  COMMAND ${FASTDDSGEN} -replace -I ${IDL_ROOT} -d ${OUT}/flat ${IDL}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fastddsgen ${IDL} failed (${rc}):\n${out}")
endif()
string(REPLACE "," ";" types "${TYPES}")
foreach(type ${types})
  get_filename_component(package ${type} DIRECTORY)
  get_filename_component(name ${type} NAME)
  file(MAKE_DIRECTORY ${OUT}/tree/${package}/msg/dds_)
  foreach(suffix _.h _PubSubTypes.h)
    if(NOT EXISTS ${OUT}/flat/${name}${suffix})
      message(FATAL_ERROR "fastddsgen did not write ${name}${suffix} for ${IDL}")
    endif()
    file(COPY ${OUT}/flat/${name}${suffix} DESTINATION ${OUT}/tree/${package}/msg/dds_)
  endforeach()
endforeach()
