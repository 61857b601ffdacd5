# startrack_ins_file: the INS file (base attitude samples as JSON lines or CSV); shared by
# `startrack simulate` (writes it beside the frames) and `startrack calibrate --base-attitude`.
add_library(startrack_ins_file STATIC ins_file.cpp)
target_link_libraries(startrack_ins_file
  PUBLIC startrack_attitude startrack_frames
  PRIVATE startrack_astro nlohmann_json::nlohmann_json startrack_warnings)
