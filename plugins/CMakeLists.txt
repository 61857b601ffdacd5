# Frame sources behind plugins/frame_source.hpp. Each plugin is a library; the registry
# (startrack_plugins) links them all and is the only thing the daemon links.
# startrack_frame_source: the FrameSource interface and its Frame; every plugin and the
# daemon's pipeline build on it.
add_library(startrack_frame_source frame_source.cpp)
target_link_libraries(startrack_frame_source PUBLIC startrack_image yaml-cpp PRIVATE startrack_warnings)
# The reader of a plugin's section (adapters/config's reader with the file and key path).
add_library(startrack_section_reader STATIC section_reader.cpp)
target_link_libraries(startrack_section_reader
  PUBLIC startrack_frame_source startrack_config PRIVATE startrack_warnings)

add_subdirectory(sim)
add_subdirectory(replay)
add_subdirectory(aravis)

# startrack_plugins: the registry, the one list of plugin names and factories (source.type is
# checked against it); the only plugin library the daemon links.
add_library(startrack_plugins registry.cpp)
target_link_libraries(startrack_plugins
  PUBLIC startrack_frame_source
  PRIVATE startrack_plugin_sim startrack_plugin_replay startrack_plugin_aravis startrack_warnings)
