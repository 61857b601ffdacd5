# startrack_version: the software version (project(VERSION)) and the git revision of the
# build, for --version and SensorHealth.software_version (core/common/version.hpp).
# The revision is found at every build by cmake/GitRevision.cmake into a one-line file that
# only core/common/version.cpp includes, rewritten only when it changes: a commit recompiles
# that file and relinks, nothing else.
set(_revision_file ${PROJECT_BINARY_DIR}/generated/startrack_git_revision.inc)
add_custom_target(startrack_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${_revision_file}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${_revision_file}
  COMMENT "git revision for --version"
  VERBATIM)
add_library(startrack_version STATIC ${PROJECT_SOURCE_DIR}/core/common/version.cpp)
add_dependencies(startrack_version startrack_git_revision)
target_include_directories(startrack_version PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(startrack_version PRIVATE
  STARTRACK_PROJECT_VERSION="${PROJECT_VERSION}")
target_link_libraries(startrack_version PRIVATE startrack_warnings)
