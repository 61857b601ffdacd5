# Frame sources behind plugins/frame_source.hpp. Each plugin is a library; the registry
# (startrack_plugins) links them all and is the only thing the daemon links.
add_library(startrack_frame_source frame_source.cpp)
target_link_libraries(startrack_frame_source PUBLIC startrack_image yaml-cpp PRIVATE startrack_warnings)

add_subdirectory(sim)
add_subdirectory(replay)
add_subdirectory(aravis)

add_library(startrack_plugins registry.cpp)
target_link_libraries(startrack_plugins
  PUBLIC startrack_frame_source
  PRIVATE startrack_plugin_sim startrack_plugin_replay startrack_plugin_aravis startrack_warnings)
