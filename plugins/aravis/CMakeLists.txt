# Placeholder until the 'aravis' plugin is built: its factory refuses with a clear message.
add_library(startrack_plugin_aravis aravis_source.cpp)
target_link_libraries(startrack_plugin_aravis PUBLIC startrack_frame_source PRIVATE startrack_warnings)
