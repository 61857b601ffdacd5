# unit tests of core/sim: the pixel-level detector, the sky scene, the frame sequence
startrack_add_test(NAME unit_sim_detector LABEL unit
  SOURCES detector_test.cpp LIBS startrack_sim_detector)
startrack_add_test(NAME unit_sim_sky_scene LABEL unit
  SOURCES sky_scene_test.cpp LIBS startrack_sim)
startrack_add_test(NAME unit_sim_sequence LABEL unit TIMEOUT 60
  SOURCES sky_sequence_test.cpp LIBS startrack_sim_sequence startrack_attitude)
