# fusion_report: the fused attitude of two heads of the seed's sensor on rendered frames
# (core/sim -> core/solve FrameSolver -> core/attitude/fusion), against the truth: per base
# axis, chi-square, each head alone, the time alignment on a moving base (issue 16).
add_executable(fusion_report fusion_report.cpp)
target_link_libraries(fusion_report PRIVATE
  startrack_solve startrack_sim startrack_sim_sequence startrack_sim_output startrack_attitude
  startrack_astro startrack_image Threads::Threads startrack_warnings)
target_compile_definitions(fusion_report PRIVATE
  STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}"
  STARTRACK_SENSOR_DIR="${PROJECT_SOURCE_DIR}/config/sensors")
