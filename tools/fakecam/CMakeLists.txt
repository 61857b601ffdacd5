# startrack_fakecam: a GigE Vision camera simulator on Aravis' fake-camera API
# (`startrack fakecam`, the aravis integration tests and bench/aravis use it).
add_library(startrack_fakecam STATIC
  genicam_xml.cpp
  pixel_packing.cpp
  scene_renderer.cpp
  fake_camera.cpp)
target_link_libraries(startrack_fakecam
  PUBLIC opencv_core startrack_sim_sequence nlohmann_json::nlohmann_json PkgConfig::ARAVIS
  PRIVATE startrack_sim_settings startrack_fits opencv_imgproc startrack_warnings)
