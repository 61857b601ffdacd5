# Adapters around libstartrack: configuration (YAML), files (FITS, images), DDS, systemd,
# SVG figures.
add_subdirectory(config)
add_subdirectory(fits)
add_subdirectory(sim_output)
add_subdirectory(dds)
add_subdirectory(systemd)
add_subdirectory(svg)
