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
  security.cpp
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

# DDS Security: Cyclone's own plugins (libdds_security_{auth,ac,crypto}.so), opened at run time
# by full path (adapters/dds/security.hpp). Debian's libddsc0debian installs them outside the
# loader's search path; an upstream build puts them next to libddsc.
get_target_property(_startrack_ddsc_location CycloneDDS::ddsc LOCATION)
get_filename_component(_startrack_ddsc_dir "${_startrack_ddsc_location}" DIRECTORY)
find_file(STARTRACK_DDS_SECURITY_AUTH_PLUGIN libdds_security_auth.so
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian "${_startrack_ddsc_dir}"
  NO_DEFAULT_PATH)
if(STARTRACK_DDS_SECURITY_AUTH_PLUGIN)
  get_filename_component(STARTRACK_DDS_SECURITY_PLUGIN_DIR "${STARTRACK_DDS_SECURITY_AUTH_PLUGIN}"
    DIRECTORY)
else()
  message(WARNING "Cyclone DDS's security plugins not found: DDS Security cannot be used")
  set(STARTRACK_DDS_SECURITY_PLUGIN_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian)
endif()
set(STARTRACK_DDS_SECURITY_PLUGIN_DIR "${STARTRACK_DDS_SECURITY_PLUGIN_DIR}" CACHE INTERNAL "")
set_source_files_properties(security.cpp PROPERTIES COMPILE_DEFINITIONS
  STARTRACK_DDS_SECURITY_PLUGIN_DIR="${STARTRACK_DDS_SECURITY_PLUGIN_DIR}")
