# The 'sim' frame source, and what it shares with the fake GigE camera (tools/fakecam):
# startrack_sim_settings = the configuration section parser and the truth JSON-lines writer.
add_library(startrack_sim_settings STATIC
  sim_settings.cpp
  truth_lines.cpp)
target_link_libraries(startrack_sim_settings
  PUBLIC startrack_section_reader startrack_sim_sequence nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE startrack_sim_output startrack_warnings)

# startrack_plugin_sim: the 'sim' frame source (live simulated frames); registered in
# startrack_plugins.
add_library(startrack_plugin_sim STATIC sim_source.cpp)
target_link_libraries(startrack_plugin_sim
  PUBLIC startrack_frame_source
  PRIVATE startrack_sim_settings startrack_warnings)
