# seed_experiment: the calibration accuracy report on the seed's simulated experiment (a
# separate command, not in ctest).
add_executable(seed_experiment seed_experiment.cpp)
target_link_libraries(seed_experiment PRIVATE startrack_calib_fit startrack_sim startrack_catalog
                      startrack_seed_scenario startrack_warnings)

# head_set_calibration: the joint calibration of two heads on rendered frames (issue 16 item
# 3): relative alignment against the truth and the held-out fused error against its floor.
add_executable(head_set_calibration head_set_calibration.cpp)
target_link_libraries(head_set_calibration PRIVATE startrack_calib_fit startrack_sim_sequence
                      startrack_sim startrack_sim_output startrack_image startrack_attitude
                      startrack_frames startrack_warnings)
# ship_leading: the leading calibration of a mounted head on a ship underway against its
# simulated INS (issue 15; docs/calibration.md "Leading mode"; a command, not in ctest).
add_executable(ship_leading ship_leading.cpp)
target_link_libraries(ship_leading PRIVATE startrack_calib_fit startrack_sim_sequence startrack_sim
                      startrack_attitude startrack_seed_scenario startrack_warnings)
