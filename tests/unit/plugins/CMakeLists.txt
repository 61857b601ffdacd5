# unit tests of the frame sources (plugins/) and their frame generator (core/sim/sky_sequence)
startrack_add_test(NAME unit_sim_sequence LABEL unit TIMEOUT 60
  SOURCES sky_sequence_test.cpp LIBS startrack_sim_sequence startrack_attitude)
startrack_add_test(NAME unit_plugin_sim LABEL unit TIMEOUT 60
  SOURCES sim_source_test.cpp LIBS startrack_plugin_sim startrack_sim_settings)
startrack_add_test(NAME unit_plugin_replay LABEL unit TIMEOUT 60
  SOURCES replay_source_test.cpp LIBS startrack_plugin_replay startrack_sim_sequence startrack_sim_output
       startrack_fits)
startrack_add_test(NAME unit_plugin_aravis_settings LABEL unit TIMEOUT 60
  SOURCES aravis_settings_test.cpp LIBS startrack_plugin_aravis)
