# The seed's simulated experiment (sensor, site, frames), shared by this accuracy test,
# tests/unit/daemon_calibration and bench/calib/seed_experiment.
add_library(startrack_seed_scenario STATIC seed_scenario.cpp ship_scenario.cpp)
target_link_libraries(startrack_seed_scenario
  PUBLIC startrack_calib_fit startrack_sim startrack_sim_sequence startrack_attitude startrack_astro
  PRIVATE startrack_warnings)

# accuracy tests of the calibration (issue 5 targets), on the simulated seed experiment
startrack_add_test(NAME accuracy_calib_seed LABEL accuracy TIMEOUT 120
  SOURCES seed_accuracy_test.cpp LIBS startrack_calib_fit startrack_sim startrack_seed_scenario)
