# Tests by layer: unit (pure library), integration (real processes), accuracy (against truth
# and independent references). Labels: unit, integration, accuracy.
add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(accuracy)
# The Debian package installed on this machine (label package; opt-in: tests/package).
add_subdirectory(package)
# libFuzzer targets for the file readers (clang++ -fsanitize=fuzzer), each with a short
# bounded ctest run labelled `fuzz`; built only with -DSTARTRACK_BUILD_FUZZ=ON.
if(STARTRACK_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
