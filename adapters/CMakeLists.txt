# Adapters around libstartrack: files (FITS, images), DDS, systemd.
add_subdirectory(fits)
add_subdirectory(sim_output)
add_subdirectory(dds)
add_subdirectory(systemd)
