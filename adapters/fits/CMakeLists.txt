# adapters/fits: FITS and image file I/O. The raster codecs are the system libraries
# themselves (libjpeg-turbo, libpng, libtiff), never OpenCV's imgcodecs: that one drags ~140
# shared libraries (GDAL, GDCM, HDF5...) into every process.
find_package(JPEG REQUIRED)  # libjpeg62-turbo-dev
find_package(PNG REQUIRED)   # libpng-dev
find_package(TIFF REQUIRED)  # libtiff-dev
# FITS frames are read by our own reader (fits_reader.hpp); cfitsio, used to write them, is
# loaded with dlopen on the first FITS write (cfitsio_library.hpp: its libcurl dependencies
# cost a process ~27 shared libraries); the soname to load is read from the library found by
# pkg-config.
include(Soname)
find_library(STARTRACK_CFITSIO_LIBRARY NAMES cfitsio HINTS ${CFITSIO_LIBRARY_DIRS} REQUIRED)
startrack_soname_of(STARTRACK_CFITSIO_SONAME ${STARTRACK_CFITSIO_LIBRARY})
# libtiff likewise, on the first TIFF read (libtiff_library.hpp: its codecs are 7 more libraries).
find_library(STARTRACK_TIFF_LIBRARY NAMES tiff REQUIRED)
startrack_soname_of(STARTRACK_LIBTIFF_SONAME ${STARTRACK_TIFF_LIBRARY})
# startrack_fits: image files in (FITS, JPEG, PNG, TIFF, PGM) and out (FITS, PNG); for the CLI,
# the replay source, sim_output and the fake camera (the fuzzer compiles the sources itself).
add_library(startrack_fits STATIC
  image_io.cpp
  calibration_frame_io.cpp
  fits_reader.cpp
  fits_table.cpp
  cfitsio_library.cpp
  libtiff_library.cpp
  jpeg_reader.cpp
  png_codec.cpp
  tiff_reader.cpp
  pgm_reader.cpp)
target_compile_definitions(startrack_fits PRIVATE
  STARTRACK_CFITSIO_SONAME="${STARTRACK_CFITSIO_SONAME}"
  STARTRACK_LIBTIFF_SONAME="${STARTRACK_LIBTIFF_SONAME}")
target_include_directories(startrack_fits PRIVATE ${CFITSIO_INCLUDE_DIRS} ${TIFF_INCLUDE_DIR})
target_link_libraries(startrack_fits
  PUBLIC startrack_image
  PRIVATE JPEG::JPEG PNG::PNG ${CMAKE_DL_LIBS} startrack_warnings)

# startrack_fits_observation: observation metadata from FITS keywords (time, site, weather,
# DUT1); for `startrack solve` and `startrack calibrate` on images.
add_library(startrack_fits_observation STATIC observation_keywords.cpp)
target_link_libraries(startrack_fits_observation
  PUBLIC startrack_fits startrack_astro startrack_frames
  PRIVATE startrack_warnings)

# startrack_fits_wcs: the FITS WCS header file of a solved frame (TAN / TAN-SIP); for
# `startrack solve --wcs-dir`.
add_library(startrack_fits_wcs STATIC wcs_file.cpp)
target_link_libraries(startrack_fits_wcs
  PUBLIC startrack_sip_wcs
  PRIVATE startrack_warnings)
