# ident_report: lost-in-space / tracking / attitude accuracy and speed on synthetic star lists
# (--frames-from stars) or on frames rendered by core/sim and solved by core/solve
# (--frames-from render).
add_executable(ident_report ident_report.cpp)
target_link_libraries(ident_report PRIVATE
  startrack_ident startrack_ident_star_lists startrack_solve startrack_sim startrack_sim_output startrack_catalog
  startrack_image Threads::Threads startrack_warnings)
target_compile_definitions(ident_report PRIVATE
  STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}"
  STARTRACK_SENSOR_DIR="${PROJECT_SOURCE_DIR}/config/sensors")

