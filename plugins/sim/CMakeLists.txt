# Placeholder until the 'sim' plugin is built: its factory refuses with a clear message.
add_library(startrack_plugin_sim sim_source.cpp)
target_link_libraries(startrack_plugin_sim PUBLIC startrack_frame_source PRIVATE startrack_warnings)
