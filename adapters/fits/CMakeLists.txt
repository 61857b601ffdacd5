# adapters/fits: FITS and image file I/O (owned by the image-extraction work)
add_library(startrack_fits STATIC image_io.cpp)
target_link_libraries(startrack_fits
  PUBLIC opencv_core
  PRIVATE PkgConfig::CFITSIO opencv_imgcodecs opencv_imgproc startrack_warnings)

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
