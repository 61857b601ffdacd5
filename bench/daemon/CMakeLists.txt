# bench_daemon_load: startrackd under load (a separate command, never a ctest): see
# bench_daemon_load.cpp.
add_executable(bench_daemon_load bench_daemon_load.cpp)
target_link_libraries(bench_daemon_load PRIVATE startrack_dds CLI11::CLI11 startrack_warnings)
target_compile_definitions(bench_daemon_load PRIVATE
  STARTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}"
  STARTRACKD_BIN="$<TARGET_FILE:startrackd>" STARTRACK_BIN="$<TARGET_FILE:startrack>")
add_dependencies(bench_daemon_load startrackd startrack)
