# core/solve on rendered frames (core/sim truth)
startrack_add_test(NAME unit_solve_frame_solver LABEL unit
  SOURCES frame_solver_test.cpp LIBS startrack_solve startrack_sim)

# core/solve/sip_wcs: the TAN-SIP WCS of a sensor model reproduces it within 0.01 px
startrack_add_test(NAME unit_solve_sip_wcs LABEL unit
  SOURCES sip_wcs_test.cpp LIBS startrack_sip_wcs)

# core/solve/solve_session: tracking prior, body-rate propagation, frame order, model slot
startrack_add_test(NAME unit_solve_session LABEL unit
  SOURCES solve_session_test.cpp LIBS startrack_solve startrack_sim)

# core/solve/solver_settings: the one table of solver settings (CLI and daemon)
startrack_add_test(NAME unit_solve_settings LABEL unit
  SOURCES solver_settings_test.cpp LIBS startrack_solve)

# core/solve/head_observation: a head's FrameSolution as the multi-head fusion's input
startrack_add_test(NAME unit_solve_head_observation LABEL unit
  SOURCES head_observation_test.cpp LIBS startrack_solve)
