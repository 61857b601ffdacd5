cmake_minimum_required(VERSION 3.25)
# C is enabled because Cyclone DDS' idlc generates C sources for the DDS types.
project(startrack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(STARTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STARTRACK_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(STARTRACK_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(STARTRACK_BUILD_PYTHON "Build the Python module (python/; when pybind11-dev is found)" ON)

# A shared library is recorded as needed only when an executable uses one of its symbols: a
# static library's PUBLIC dependency (Ceres through the header-only sensor models, say) then
# costs a process nothing it does not call. Every library loaded is ~0.5-1 ms of start-up.
add_link_options(LINKER:--as-needed)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(Warnings)
include(Dependencies)
include(Testing)
include(Version)

# Every header is included by its path from the repository root: "core/astro/time_scales.hpp".
include_directories(${PROJECT_SOURCE_DIR})

# Where the CLI and tests look for stellarium-data, and where development state (catalog,
# pattern database, calibrations) goes for the tests and benchmarks. The programs' own
# defaults are the installed ones (cmake/Packaging.cmake: /var/lib/startrack).
set(STARTRACK_STELLARIUM_STARS_DIR "/usr/share/stellarium/stars/default" CACHE PATH
    "Stellarium's default star catalog folder (Debian package stellarium-data)")
set(STARTRACK_STATE_DIR "${PROJECT_BINARY_DIR}/state" CACHE PATH "Development state directory")
file(MAKE_DIRECTORY ${STARTRACK_STATE_DIR})
# The installed locations compiled into the programs (generated/install_paths.hpp).
include(InstallPaths)

enable_testing()

add_subdirectory(core)
add_subdirectory(adapters)
add_subdirectory(plugins)
add_subdirectory(daemon)
add_subdirectory(tools)
if(STARTRACK_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(tests)
if(STARTRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Install rules and the Debian package (scripts/package.sh), after every target exists.
include(Packaging)
