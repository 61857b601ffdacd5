# Placeholder until the 'replay' plugin is built: its factory refuses with a clear message.
add_library(startrack_plugin_replay replay_source.cpp)
target_link_libraries(startrack_plugin_replay PUBLIC startrack_frame_source PRIVATE startrack_warnings)
