# integration tests: aravis. GigE Vision on 127.0.0.1 against the in-process fake camera of
# tools/fakecam. All share GVCP port 3956 on 127.0.0.1: RESOURCE_LOCK gige_127_0_0_1
# (the daemon's end-to-end fakecam test must take the same lock).
foreach(name aravis_frames aravis_features aravis_network)
  startrack_add_test(NAME ${name}_test LABEL integration TIMEOUT 60
    SOURCES ${name}_test.cpp
    LIBS startrack_plugin_aravis startrack_fakecam yaml-cpp opencv_imgcodecs)
  set_tests_properties(${name}_test PROPERTIES RESOURCE_LOCK gige_127_0_0_1 RUN_SERIAL TRUE)
endforeach()

# `startrack fakecam` as a process (sky from config/sensors/seed-2deg.yaml, synthetic stars).
startrack_add_test(NAME fakecam_cli_test LABEL integration TIMEOUT 60
  SOURCES fakecam_cli_test.cpp
  LIBS startrack_plugin_aravis startrack_fakecam yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(fakecam_cli_test PRIVATE STARTRACK_CLI="$<TARGET_FILE:startrack>")
add_dependencies(fakecam_cli_test startrack)
set_tests_properties(fakecam_cli_test PROPERTIES RESOURCE_LOCK gige_127_0_0_1 RUN_SERIAL TRUE)
