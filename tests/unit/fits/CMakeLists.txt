# unit tests of adapters/fits: image files, WCS files, FITS observation keywords
# OpenCV's imgcodecs only writes test files and decodes references here (never in startrack).
startrack_add_test(NAME unit_fits_image_io LABEL unit
  SOURCES image_io_test.cpp LIBS startrack_fits startrack_image startrack_sim_detector
  opencv_imgcodecs)
find_package(TIFF REQUIRED)  # libtiff-dev: writes the tiled and planar TIFFs OpenCV cannot
startrack_add_test(NAME unit_fits_codecs LABEL unit
  SOURCES raster_codecs_test.cpp LIBS startrack_fits opencv_imgcodecs TIFF::TIFF)

# adapters/fits/dynamic_library.hpp: the dlopen loader of cfitsio and libtiff
startrack_add_test(NAME unit_fits_dynamic_library LABEL unit
  SOURCES dynamic_library_test.cpp LIBS ${CMAKE_DL_LIBS})

# adapters/fits/wcs_file: valid FITS records, read back by cfitsio
startrack_add_test(NAME unit_fits_wcs_file LABEL unit
  SOURCES wcs_file_test.cpp LIBS startrack_fits_wcs PkgConfig::CFITSIO)

startrack_add_test(NAME unit_fits_observation_keywords LABEL unit
  SOURCES observation_keywords_test.cpp LIBS startrack_fits_observation)
