# unit tests of core/image (extraction on frames rendered by core/sim/detector)
startrack_add_test(NAME unit_image_extract LABEL unit
  SOURCES extract_test.cpp LIBS startrack_image startrack_sim_detector)
# dark, flat and mask (core/image/pixel_correction) and the learned fixed-pattern map
# (core/image/fixed_pattern), on frames with core/sim/detector's hot pixels
startrack_add_test(NAME unit_image_pixel_correction LABEL unit
  SOURCES pixel_correction_test.cpp LIBS startrack_image startrack_sim_detector)
startrack_add_test(NAME unit_image_low_noise LABEL unit
  SOURCES low_noise_test.cpp LIBS startrack_image startrack_sim_detector)
# tiled extraction: strips and per-component pieces run by a TileRunner give the single
# pass's result bit for bit (stars on seams, 1-pixel frames, overflow)
startrack_add_test(NAME unit_image_extract_tiles LABEL unit
  SOURCES extract_tiles_test.cpp LIBS startrack_image startrack_sim_detector Threads::Threads)
# the background mesh in bands: its rows of cells run by a TileRunner give the single pass's
# map bit for bit (8-bit quantised fit, 16-bit histogram, float with NaN cells)
startrack_add_test(NAME unit_image_background_bands LABEL unit
  SOURCES background_bands_test.cpp LIBS startrack_image startrack_sim_detector Threads::Threads)
