# unit tests of core/image (extraction on frames rendered by core/sim/detector)
startrack_add_test(NAME unit_image_extract LABEL unit
  SOURCES extract_test.cpp LIBS startrack_image startrack_sim_detector)
startrack_add_test(NAME unit_image_low_noise LABEL unit
  SOURCES low_noise_test.cpp LIBS startrack_image startrack_sim_detector)
