# adapters/fits: FITS and image file I/O (owned by the image-extraction work). The raster
# codecs are the system libraries themselves (libjpeg-turbo, libpng, libtiff), never OpenCV's
# imgcodecs: that one drags ~140 shared libraries (GDAL, GDCM, HDF5...) into every process.
find_package(JPEG REQUIRED)  # libjpeg62-turbo-dev
find_package(PNG REQUIRED)   # libpng-dev
find_package(TIFF REQUIRED)  # libtiff-dev
add_library(startrack_fits STATIC
  image_io.cpp
  jpeg_reader.cpp
  png_codec.cpp
  tiff_reader.cpp
  pgm_reader.cpp)
target_link_libraries(startrack_fits
  PUBLIC opencv_core
  PRIVATE PkgConfig::CFITSIO JPEG::JPEG PNG::PNG TIFF::TIFF startrack_warnings)

# Observation metadata from FITS keywords (time, site, weather, DUT1) for calibrate/solve
# (calibration helper).
add_library(startrack_fits_observation STATIC observation_keywords.cpp)
target_link_libraries(startrack_fits_observation
  PUBLIC startrack_fits startrack_astro
  PRIVATE startrack_warnings)

# The FITS WCS header file of a solved frame (TAN / TAN-SIP; `startrack solve --wcs-dir`)
add_library(startrack_fits_wcs STATIC wcs_file.cpp)
target_link_libraries(startrack_fits_wcs
  PUBLIC startrack_sip_wcs
  PRIVATE startrack_warnings)
