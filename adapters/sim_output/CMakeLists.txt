# startrack_sim_output: the simulator's files. Sensor descriptions (YAML), simulated frames as
# FITS and a quick-look PNG, and the truth sidecar (JSON); for `startrack simulate`, the sim
# source's settings, ident_report and bench_sim.
add_library(startrack_sim_output STATIC
  sensor_file.cpp
  sim_fits.cpp
  truth_json.cpp)
target_link_libraries(startrack_sim_output
  PUBLIC startrack_sim nlohmann_json::nlohmann_json
  PRIVATE startrack_warnings startrack_fits startrack_config)
