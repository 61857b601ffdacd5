# python/: the `startrack` Python extension module (pybind11, Debian's pybind11-dev; numpy
# from python3-numpy). Thin bindings over the libraries the CLI links: core/image extraction,
# core/solve (SolveSession, FrameSolver::solve_centroids, the solver settings table),
# core/ident's pattern database, adapters/fits for image files, adapters/dds for Monitor.
# docs/python.md describes the API. Built into <build>/python/startrack.<abi>.so: tests and
# users put that folder on PYTHONPATH.
#
# On by default when pybind11 and the Python headers are found. Not built in the sanitizer
# tree: the interpreter that would load the module is not instrumented (ASan must be the
# first library of the process), so its tests could not run there.
if(STARTRACK_SANITIZE)
  message(STATUS "Python bindings: not built with STARTRACK_SANITIZE (python3 is not instrumented)")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
# Debian's interpreter, whose numpy is python3-numpy: a pyenv or virtualenv python3 earlier on
# PATH would lack it (and its headers would not be python3-dev's). -DPython3_EXECUTABLE=...
# chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_Development.Module_FOUND)
  message(STATUS "Python bindings: not built (pybind11-dev or python3-dev not found)")
  return()
endif()

pybind11_add_module(startrack_python MODULE
  module.cpp
  numpy_image.cpp
  solution_dict.cpp
  monitor.cpp)
set_target_properties(startrack_python PROPERTIES
  OUTPUT_NAME startrack
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(startrack_python PRIVATE
  startrack_solve startrack_ident startrack_image startrack_attitude startrack_astro
  startrack_fits startrack_fits_observation startrack_calib_fit startrack_dds startrack_version
  nlohmann_json::nlohmann_json startrack_warnings)

# A shared object can only take position-independent code: every static library of
# startrack the module links (directly or through others) is compiled with -fPIC. The same
# objects then serve the executables (a PIE links PIC objects as well).
function(startrack_position_independent target)
  get_property(seen GLOBAL PROPERTY STARTRACK_PIC_SEEN)
  if(${target} IN_LIST seen)
    return()
  endif()
  set_property(GLOBAL APPEND PROPERTY STARTRACK_PIC_SEEN ${target})
  get_target_property(imported ${target} IMPORTED)
  if(imported)
    return()
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "STATIC_LIBRARY" OR type STREQUAL "OBJECT_LIBRARY")
    set_property(TARGET ${target} PROPERTY POSITION_INDEPENDENT_CODE ON)
  endif()
  set(libs "")
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(direct ${target} LINK_LIBRARIES)
    if(direct)
      list(APPEND libs ${direct})
    endif()
  endif()
  get_target_property(interface ${target} INTERFACE_LINK_LIBRARIES)
  if(interface)
    list(APPEND libs ${interface})
  endif()
  foreach(lib IN LISTS libs)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" lib "${lib}")
    if(TARGET ${lib})
      startrack_position_independent(${lib})
    endif()
  endforeach()
endfunction()
startrack_position_independent(startrack_python)

# `ctest -L unit` built by the unit target too (scripts/test.sh with BUILD_TARGET).
add_dependencies(startrack_unit_tests startrack_python)

# startrack_add_python_test(NAME name LABEL unit|integration SCRIPT file.py [TIMEOUT s]
#                           [FIXTURES ...]): a Python test script (plain unittest) run by
# python3 with the module's folder and the script's own folder on PYTHONPATH, the paths of the
# executables and data folders in the environment, and DDS on loopback.
set(STARTRACK_REALSKY_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real-sky" CACHE PATH
    "The real-sky photographs (README there); the Python real-sky test skips without them")
set_property(GLOBAL PROPERTY STARTRACK_PYTHON3 ${Python3_EXECUTABLE})
function(startrack_add_python_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL;SCRIPT;TIMEOUT" "FIXTURES" ${ARGN})
  get_property(python3 GLOBAL PROPERTY STARTRACK_PYTHON3)
  add_test(NAME ${ARG_NAME}
    COMMAND ${python3} -B ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_SCRIPT} -v)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABEL}" TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:startrack_python>:${CMAKE_CURRENT_SOURCE_DIR};STARTRACK_BIN=$<TARGET_FILE:startrack>;STARTRACKD_BIN=$<TARGET_FILE:startrackd>;STARTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR};STARTRACK_STATE_DIR=${STARTRACK_STATE_DIR};STARTRACK_REALSKY_DIR=${STARTRACK_REALSKY_DIR};CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
  if(ARG_FIXTURES)
    set_tests_properties(${ARG_NAME} PROPERTIES FIXTURES_REQUIRED "${ARG_FIXTURES}")
  endif()
endfunction()
