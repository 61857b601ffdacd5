# Benchmarks and accuracy reports: separate commands, never part of ctest.
# Each module's benchmarks live in their own subfolder.
add_subdirectory(catalog)
add_subdirectory(image)
add_subdirectory(sim)
add_subdirectory(ident)
add_subdirectory(attitude)
add_subdirectory(calib)
add_subdirectory(aravis)
add_subdirectory(daemon)
