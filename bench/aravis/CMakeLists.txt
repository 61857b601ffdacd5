# bench_aravis: acquisition throughput and copy cost over GigE Vision on loopback against
# `startrack fakecam` (a separate command, never a ctest).
add_executable(bench_aravis bench_aravis.cpp)
target_link_libraries(bench_aravis PRIVATE startrack_plugin_aravis yaml-cpp startrack_warnings)
target_compile_definitions(bench_aravis PRIVATE STARTRACK_CLI="$<TARGET_FILE:startrack>")
add_dependencies(bench_aravis startrack)
