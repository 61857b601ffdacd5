# unit tests of core/ident
startrack_add_test(NAME unit_ident LABEL unit
  SOURCES identifier_test.cpp database_test.cpp point_sources_test.cpp LIBS startrack_ident startrack_ident_star_lists)
