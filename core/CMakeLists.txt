# libstartrack: pure algorithms and data. No threads, no sockets, no globals.
# One static library per module, so the layering is visible and enforced by the linker:
#   astro <- catalog <- sim, image (independent), calib (sensor models) <- sim
add_subdirectory(astro)
add_subdirectory(catalog)
add_subdirectory(image)
add_subdirectory(calib)
add_subdirectory(sim)
add_subdirectory(attitude)
add_subdirectory(ident)
add_subdirectory(solve)
