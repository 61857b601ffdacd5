# daemon/pipeline: queue, reorder, worker pool on rendered frames
startrack_add_test(NAME unit_daemon_pipeline LABEL unit
  SOURCES pipeline_test.cpp LIBS startrack_pipeline startrack_sim)
