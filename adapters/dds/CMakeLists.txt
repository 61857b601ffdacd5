# adapters/dds: startrack's DDS interface (idl/startrack.idl) on the Cyclone DDS C API.
#
# The C types come from idlc at build time (generated into this build folder as
# idl/startrack.{c,h}; include them as "idl/startrack.h"). The generated C file is compiled
# once, into startrack_dds; users get its header folder through startrack_dds.
idlc_generate(TARGET startrack_dds_types
  BASE_DIR ${PROJECT_SOURCE_DIR}
  FILES ${PROJECT_SOURCE_DIR}/idl/startrack.idl)

# startrack_dds: RAII Cyclone entities, QoS per topic, Timestamp, JSON of the messages; for
# startrackd's service, the CLI's monitor and calibrate --remote, benches and tests.
add_library(startrack_dds STATIC
  dds_error.cpp
  participant.cpp
  status.cpp
  qos.cpp
  timestamp.cpp
  enum_names.cpp
  json.cpp)
target_link_libraries(startrack_dds
  PUBLIC CycloneDDS::ddsc nlohmann_json::nlohmann_json
  PRIVATE startrack_dds_types startrack_astro startrack_warnings)
target_include_directories(startrack_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(startrack_dds startrack_dds_types_generate)
