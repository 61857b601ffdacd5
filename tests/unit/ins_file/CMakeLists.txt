# unit tests of adapters/ins_file: the INS file's two forms, the writer, the messages
startrack_add_test(NAME unit_ins_file LABEL unit
  SOURCES ins_file_test.cpp LIBS startrack_ins_file)
