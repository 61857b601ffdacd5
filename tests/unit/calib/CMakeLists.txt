# unit tests of core/calib
startrack_add_test(NAME unit_calib_sensor_models LABEL unit
  SOURCES sensor_models_test.cpp LIBS startrack_calib)

# core/calib's fits and calibration files
startrack_add_test(NAME unit_calib_fit LABEL unit
  SOURCES calib_fit_test.cpp LIBS startrack_calib_fit)
startrack_add_test(NAME unit_calib_file LABEL unit
  SOURCES calibration_file_test.cpp LIBS startrack_calib_fit)
startrack_add_test(NAME unit_calib_run LABEL unit
  SOURCES calibration_run_test.cpp LIBS startrack_calib_fit startrack_sim startrack_seed_scenario)
startrack_add_test(NAME unit_calib_frames LABEL unit
  SOURCES calibration_frames_test.cpp LIBS startrack_calibration_frames)
# core/calib/head_set_fit: the set calibration of two heads (synthetic stars, seconds)
startrack_add_test(NAME unit_calib_head_set LABEL unit
  SOURCES head_set_fit_test.cpp LIBS startrack_calib_fit startrack_frames)
startrack_add_test(NAME unit_calib_leading_mounting LABEL unit
  SOURCES leading_mounting_test.cpp LIBS startrack_calib_fit startrack_sim startrack_seed_scenario)
