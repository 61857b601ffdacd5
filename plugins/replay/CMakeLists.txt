# startrack_plugin_replay: the 'replay' frame source, a folder of FITS/PNG/TIFF/JPEG/PGM frames
# with their times; registered in startrack_plugins.
add_library(startrack_plugin_replay STATIC
  replay_settings.cpp
  replay_source.cpp)
target_link_libraries(startrack_plugin_replay
  PUBLIC startrack_section_reader
  PRIVATE startrack_sim_sequence startrack_fits startrack_warnings)
