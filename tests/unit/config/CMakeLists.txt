# unit tests of adapters/config (the one YAML reader and the one sensor-model reader)
startrack_add_test(NAME unit_config LABEL unit TIMEOUT 60
  SOURCES yaml_reader_test.cpp sensor_model_yaml_test.cpp LIBS startrack_config)
