# startrackd: typed settings (config/), calibration manager (calibration/), pipeline and main.
add_subdirectory(config)
add_subdirectory(calibration)
