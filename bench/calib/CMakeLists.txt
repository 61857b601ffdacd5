# seed_experiment: the calibration accuracy report on the seed's simulated experiment (a
# separate command, not in ctest).
add_executable(seed_experiment seed_experiment.cpp)
target_link_libraries(seed_experiment PRIVATE startrack_calib_fit startrack_sim startrack_catalog
                      startrack_seed_scenario startrack_warnings)
