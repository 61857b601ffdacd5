# The installed locations compiled into startrack and startrackd, in ONE generated header
# (generated/install_paths.hpp, from cmake/install_paths.hpp.in). The same values are what
# cmake/Packaging.cmake installs and the units in deploy/ name, so an installed program finds
# its files without options. Builds for the tests keep these defaults too: tests and scripts
# pass their own paths (STARTRACK_STATE_DIR, --state-dir, --config, --db, ...).
set(STARTRACK_DEFAULT_STATE_DIR "/var/lib/startrack" CACHE PATH
    "State directory compiled into the programs (catalog, pattern database, calibrations)")
set(STARTRACK_DEFAULT_CONFIG_FILE "/etc/startrack/startrackd.yaml" CACHE FILEPATH
    "startrackd's default configuration file")
set(STARTRACK_KSTARS_STARS_DAT "/usr/share/kstars/stars.dat" CACHE FILEPATH
    "KStars' stars.dat (Debian package kstars-data), the catalog's epoch reference")
configure_file(${PROJECT_SOURCE_DIR}/cmake/install_paths.hpp.in
               ${PROJECT_BINARY_DIR}/generated/install_paths.hpp @ONLY)
# Included as "generated/install_paths.hpp", like every header by its path from a root; only
# the targets that link startrack_install_paths see the build folder (the compile commands of
# all others stay as they were, and so their ccache entries).
add_library(startrack_install_paths INTERFACE)
target_include_directories(startrack_install_paths INTERFACE ${PROJECT_BINARY_DIR})
