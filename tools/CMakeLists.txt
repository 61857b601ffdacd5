add_subdirectory(fakecam)
add_subdirectory(startrack)
