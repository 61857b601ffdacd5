# startrack_plugin_aravis: the 'aravis' frame source, GigE Vision cameras through libaravis 0.8
# (docs/camera.md); registered in startrack_plugins, also driven by bench_aravis.
add_library(startrack_plugin_aravis
  aravis_settings.cpp
  pixel_copy.cpp
  frame_time.cpp
  camera_session.cpp
  aravis_source.cpp)
target_link_libraries(startrack_plugin_aravis
  PUBLIC startrack_section_reader
  PRIVATE PkgConfig::ARAVIS startrack_astro startrack_warnings)
