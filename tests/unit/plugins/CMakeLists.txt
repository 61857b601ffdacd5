# unit tests of the frame sources (plugins/) and their frame generator (core/sim/sky_sequence)
startrack_add_test(NAME unit_sim_sequence LABEL unit TIMEOUT 60
  SOURCES sky_sequence_test.cpp LIBS startrack_sim_sequence startrack_attitude)
