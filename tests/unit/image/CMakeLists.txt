# unit tests of core/image, core/sim/detector and adapters/fits (image/extraction engineer)
startrack_add_test(NAME unit_image_detector LABEL unit
  SOURCES detector_test.cpp LIBS startrack_sim_detector)
startrack_add_test(NAME unit_image_extract LABEL unit
  SOURCES extract_test.cpp LIBS startrack_image startrack_sim_detector)
# OpenCV's imgcodecs only writes test files and decodes references here (never in startrack).
startrack_add_test(NAME unit_image_io LABEL unit
  SOURCES image_io_test.cpp LIBS startrack_fits startrack_image startrack_sim_detector
  opencv_imgcodecs)
find_package(TIFF REQUIRED)  # libtiff-dev: writes the tiled and planar TIFFs OpenCV cannot
startrack_add_test(NAME unit_image_codecs LABEL unit
  SOURCES raster_codecs_test.cpp LIBS startrack_fits opencv_imgcodecs TIFF::TIFF)
