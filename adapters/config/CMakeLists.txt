# adapters/config: the one YAML configuration reader (typed values, key path, file and line in
# every error) and the one reader of a sensor model from YAML, used by startrackd's settings,
# every frame source's section and the simulator's sensor files.
add_library(startrack_config STATIC
  yaml_reader.cpp
  sensor_model_yaml.cpp
  dds_security_yaml.cpp
  mounting_yaml.cpp)
target_link_libraries(startrack_config
  PUBLIC startrack_calib startrack_frames yaml-cpp
  PRIVATE PkgConfig::LIBYAML startrack_warnings)
