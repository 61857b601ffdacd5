# Calibration accuracy reports (calibration engineer): separate commands, not in ctest.
add_executable(seed_experiment seed_experiment.cpp)
target_link_libraries(seed_experiment PRIVATE startrack_calib_fit startrack_sim startrack_catalog
                      startrack_seed_scenario startrack_warnings)
