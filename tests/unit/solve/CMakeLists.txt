# core/solve on rendered frames (core/sim truth)
startrack_add_test(NAME unit_solve_frame_solver LABEL unit
  SOURCES frame_solver_test.cpp LIBS startrack_solve startrack_sim)
