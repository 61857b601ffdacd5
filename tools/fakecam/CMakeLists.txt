add_library(startrack_fakecam INTERFACE)  # placeholder until the fakecam is built
