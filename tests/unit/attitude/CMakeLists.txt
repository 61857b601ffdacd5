# unit tests of core/attitude
startrack_add_test(NAME unit_attitude LABEL unit
  SOURCES wahba_test.cpp boresight_test.cpp LIBS startrack_attitude)
startrack_add_test(NAME unit_attitude_frames LABEL unit
  SOURCES frames_test.cpp ros_frames_test.cpp mounting_test.cpp LIBS startrack_frames startrack_attitude)
# core/attitude/fusion: several heads, one attitude (synthetic stars, no pixels)
startrack_add_test(NAME unit_attitude_fusion LABEL unit
  SOURCES fusion_test.cpp LIBS startrack_attitude)
