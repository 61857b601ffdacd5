startrack_add_test(NAME unit_astro_gnomonic LABEL unit
  SOURCES gnomonic_test.cpp LIBS startrack_astro)
startrack_add_test(NAME unit_astro_erfa_reference LABEL unit
  SOURCES erfa_reference_test.cpp LIBS startrack_astro)
startrack_add_test(NAME unit_astro_meeus LABEL unit
  SOURCES meeus_test.cpp LIBS startrack_astro)
startrack_add_test(NAME unit_astro_zenith LABEL unit
  SOURCES zenith_test.cpp LIBS startrack_astro)
startrack_add_test(NAME unit_astro_iers_table LABEL unit
  SOURCES iers_table_test.cpp LIBS startrack_astro GTest::gmock)
startrack_add_test(NAME unit_astro_bad_input LABEL unit
  SOURCES bad_input_test.cpp LIBS startrack_astro GTest::gmock)
startrack_add_test(NAME unit_astro_posix_time LABEL unit
  SOURCES posix_time_test.cpp LIBS startrack_astro)
