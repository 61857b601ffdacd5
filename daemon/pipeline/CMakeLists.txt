# startrack_pipeline: the frame pipeline, acquisition -> bounded queue -> worker pool ->
# reorder -> sink; for startrackd's service.
add_library(startrack_pipeline STATIC pipeline.cpp)
target_link_libraries(startrack_pipeline
  PUBLIC startrack_solve startrack_frame_source Threads::Threads
  PRIVATE startrack_warnings)
