# startrack_image: frame views, background mesh, detection, centroids (extract_stars); for
# solve, the CLI's extract, the calibration manager and the extraction benches.
add_library(startrack_image STATIC
  background.cpp
  quantised_noise.cpp
  sharpness.cpp
  patch.cpp
  centroid.cpp
  extract.cpp
  pixel_correction.cpp
  fixed_pattern.cpp)
target_link_libraries(startrack_image
  PUBLIC Eigen3::Eigen
  PRIVATE startrack_warnings)
# The per-pixel loops (detection pass, PSF fit) are written to vectorise; -O3 lets GCC do so.
set_source_files_properties(extract.cpp centroid.cpp background.cpp PROPERTIES COMPILE_OPTIONS -O3)
