# startrack_add_test(NAME name LABEL unit|integration|accuracy SOURCES ... LIBS ...)
# One GoogleTest executable per call, registered with ctest under its label, so that
# `ctest -L unit` runs the unit layer alone (the sanitizer build does exactly that).
# Every unit-labelled test executable, so the sanitizer build of .ci/run can build the unit
# layer alone (`cmake --build ... --target startrack_unit_tests`).
# Every test runs with STARTRACK_STATE_DIR=build/state: a CLI default (catalog, database) then
# means the build's state, never the installed /var/lib/startrack.
add_custom_target(startrack_unit_tests)

function(startrack_add_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL;TIMEOUT" "SOURCES;LIBS;FIXTURES" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  # Tests may compare and write frames with OpenCV (core/image/opencv_interop.hpp); startrack's
  # own libraries do not link it.
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
                        opencv_core startrack_warnings)
  target_compile_definitions(${ARG_NAME} PRIVATE
    STARTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STARTRACK_STATE_DIR="${STARTRACK_STATE_DIR}"
    STARTRACK_STELLARIUM_STARS_DIR="${STARTRACK_STELLARIUM_STARS_DIR}")
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME})
  if(ARG_LABEL STREQUAL "unit")
    add_dependencies(startrack_unit_tests ${ARG_NAME})
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABEL}" TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml;STARTRACK_STATE_DIR=${STARTRACK_STATE_DIR}")
  if(ARG_FIXTURES)
    set_tests_properties(${ARG_NAME} PROPERTIES FIXTURES_REQUIRED "${ARG_FIXTURES}")
  endif()
endfunction()
