# Benchmarks and accuracy reports of core/image (separate commands, not in ctest).
# extraction_accuracy: centroid errors and their reported sigmas on rendered frames.
add_executable(extraction_accuracy extraction_accuracy.cpp)
target_link_libraries(extraction_accuracy PRIVATE startrack_image startrack_sim_detector
                      startrack_warnings)

# bench_extraction: extraction time per frame (Google Benchmark), single pass and in tiles on
# daemon/pipeline/tile_helpers.hpp (header only).
add_executable(bench_extraction bench_extraction.cpp)
target_link_libraries(bench_extraction PRIVATE startrack_image startrack_sim_detector
                      benchmark::benchmark startrack_warnings Threads::Threads)

# compare_sextractor: side-by-side with Debian's source-extractor (run:
# bench/image/compare_sextractor.sh).
add_executable(compare_sextractor compare_sextractor.cpp)
target_link_libraries(compare_sextractor PRIVATE startrack_image startrack_sim_detector
                      startrack_fits startrack_warnings)
# The benches keep OpenCV for frame arithmetic (core/image/opencv_interop.hpp).
target_link_libraries(extraction_accuracy PRIVATE opencv_core)
target_link_libraries(bench_extraction PRIVATE opencv_core)
target_link_libraries(compare_sextractor PRIVATE opencv_core)

# bench_pixel_correction: solved fraction of hard-class 8-bit frames with thousands of hot
# pixels, without correction, with a dark frame and with the learned fixed-pattern map.
add_executable(bench_pixel_correction bench_pixel_correction.cpp)
target_link_libraries(bench_pixel_correction PRIVATE startrack_solve startrack_sim startrack_sim_output
                      startrack_catalog
                      startrack_ident startrack_image startrack_warnings)
target_compile_definitions(bench_pixel_correction PRIVATE
  STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}")

# tiles_identity: tiled extraction (two threads) against the single pass on real files.
add_executable(tiles_identity tiles_identity.cpp)
target_link_libraries(tiles_identity PRIVATE startrack_image startrack_fits startrack_warnings
                      Threads::Threads)
