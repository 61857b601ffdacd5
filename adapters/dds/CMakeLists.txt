add_library(startrack_dds INTERFACE)  # placeholder until the DDS adapter is built
