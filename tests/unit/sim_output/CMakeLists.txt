# unit tests of adapters/sim_output: sensor YAML files, truth JSON, simulated FITS
startrack_add_test(NAME unit_sim_output LABEL unit
  SOURCES sensor_file_test.cpp truth_json_test.cpp LIBS startrack_sim_output startrack_fits)
