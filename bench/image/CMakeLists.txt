# benchmarks and accuracy reports of core/image (image/extraction engineer)
add_executable(extraction_accuracy extraction_accuracy.cpp)
target_link_libraries(extraction_accuracy PRIVATE startrack_image startrack_sim_detector
                      startrack_warnings)

add_executable(bench_extraction bench_extraction.cpp)
target_link_libraries(bench_extraction PRIVATE startrack_image startrack_sim_detector
                      benchmark::benchmark startrack_warnings)

# Side-by-side with Debian's source-extractor (run: bench/image/compare_sextractor.sh).
add_executable(compare_sextractor compare_sextractor.cpp)
target_link_libraries(compare_sextractor PRIVATE startrack_image startrack_sim_detector
                      startrack_fits startrack_warnings)
# The benches keep OpenCV for frame arithmetic (core/image/opencv_interop.hpp).
target_link_libraries(extraction_accuracy PRIVATE opencv_core)
target_link_libraries(bench_extraction PRIVATE opencv_core)
target_link_libraries(compare_sextractor PRIVATE opencv_core)
