# unit tests of the frame sources (plugins/)
startrack_add_test(NAME unit_plugin_sim LABEL unit TIMEOUT 60
  SOURCES sim_source_test.cpp LIBS startrack_plugin_sim startrack_sim_settings)
startrack_add_test(NAME unit_plugin_replay LABEL unit TIMEOUT 60
  SOURCES replay_source_test.cpp replay_skips_test.cpp LIBS startrack_plugin_replay startrack_sim_sequence startrack_sim_output
       startrack_fits)
startrack_add_test(NAME unit_plugin_aravis_settings LABEL unit TIMEOUT 60
  SOURCES aravis_settings_test.cpp LIBS startrack_plugin_aravis)
