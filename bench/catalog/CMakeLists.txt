# bench_catalog: benchmarks of core/catalog, cone query and apparent places per second, on the real
# catalog (build it first: startrack catalog build). Run: build/bench/catalog/bench_catalog
add_executable(bench_catalog bench_catalog.cpp)
target_link_libraries(bench_catalog PRIVATE startrack_catalog benchmark::benchmark
                      startrack_warnings)
target_compile_definitions(bench_catalog PRIVATE STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}")
