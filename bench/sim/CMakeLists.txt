# bench_sim: the simulator's truth computation and rendering time per frame.
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE startrack_sim startrack_sim_output benchmark::benchmark
                      startrack_warnings)
target_compile_definitions(bench_sim PRIVATE STARTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_sim PRIVATE opencv_core)  # frame arithmetic (core/image/opencv_interop.hpp)
