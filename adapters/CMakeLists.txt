# Adapters around libstartrack: configuration (YAML), files (FITS, images), DDS (native and
# ROS 2 types), systemd, SVG figures.
add_subdirectory(config)
add_subdirectory(fits)
add_subdirectory(sim_output)
add_subdirectory(ins_file)
add_subdirectory(dds)
add_subdirectory(ros2)
add_subdirectory(systemd)
add_subdirectory(svg)
