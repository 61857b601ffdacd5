# Install rules and the Debian package of startrack (scripts/package.sh builds it).
#
# Why CPack's DEB generator and not a debian/ folder with dpkg-buildpackage: the install rules
# below are the one description of what goes where, used by `cmake --install` and the package
# alike; the package is made from the build tree the tests ran in (scripts/test.sh, CI), so
# packaging costs no second build (only strip, dpkg-shlibdeps and compression: 1-2 min) and
# its output stays inside the build folder (dpkg-buildpackage writes into the parent of the
# source tree and builds everything again in its own folder). docs/packaging.md.
# What debhelper would generate is written out in deploy/debian/ instead: the
# maintainer scripts (sysusers, tmpfiles, systemd, first-start preparation), copyright,
# changelog; conffiles are listed here. lintian checks the result (tests/package).
#
# Layout (the paths compiled in: cmake/InstallPaths.cmake):
#   /usr/bin        startrack, startrack-calibrate, startrack-monitor, startrack-fakecam,
#                   startrack-status, startrack-calibration
#                   (`startrack CMD` runs startrack-CMD from its own folder:
#                   tools/startrack/external_commands.cpp)
#   /usr/sbin       startrackd
#   /lib/systemd/system   startrackd.service, startrackd@.service
#   /usr/lib/sysusers.d, /usr/lib/tmpfiles.d   startrack.conf (user; /var/lib/startrack)
#   /etc/startrack  startrackd.yaml, cyclonedds.xml, sensors/*.yaml (conffiles)
#   /usr/share/doc/startrack, /usr/share/man, /usr/share/bash-completion/completions
include(GNUInstallDirs)

set(STARTRACK_SYSTEMD_UNIT_DIR "/lib/systemd/system" CACHE PATH
    "systemd system unit folder (pkg-config systemd: systemdsystemunitdir)")
set(STARTRACK_SYSUSERS_DIR "/usr/lib/sysusers.d" CACHE PATH "sysusers.d folder")
set(STARTRACK_TMPFILES_DIR "/usr/lib/tmpfiles.d" CACHE PATH "tmpfiles.d folder")
get_filename_component(startrack_config_dir "${STARTRACK_DEFAULT_CONFIG_FILE}" DIRECTORY)

# ---------------------------------------------------------------- programs
install(TARGETS startrack startrack-calibrate startrack-monitor startrack-fakecam
                startrack-status startrack-calibration
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS startrackd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
# The DDS Security CAs, identities and signed documents (openssl only; docs/operations.md).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/security/make-security.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/startrack)

# ---------------------------------------------------------------- systemd, user, state
install(FILES ${PROJECT_SOURCE_DIR}/deploy/startrackd.service
              ${PROJECT_SOURCE_DIR}/deploy/startrackd@.service
        DESTINATION ${STARTRACK_SYSTEMD_UNIT_DIR})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/sysusers.d/startrack.conf
        DESTINATION ${STARTRACK_SYSUSERS_DIR})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/tmpfiles.d/startrack.conf
        DESTINATION ${STARTRACK_TMPFILES_DIR})

# ---------------------------------------------------------------- configuration (conffiles)
file(GLOB startrack_sensor_files ${PROJECT_SOURCE_DIR}/config/sensors/*.yaml)
install(FILES ${PROJECT_SOURCE_DIR}/config/startrackd.yaml
              ${PROJECT_SOURCE_DIR}/deploy/cyclonedds.xml
        DESTINATION ${startrack_config_dir})
install(FILES ${startrack_sensor_files} DESTINATION ${startrack_config_dir}/sensors)
set(startrack_conffiles "${STARTRACK_DEFAULT_CONFIG_FILE}\n${startrack_config_dir}/cyclonedds.xml\n")
foreach(sensor_file IN LISTS startrack_sensor_files)
  get_filename_component(name ${sensor_file} NAME)
  string(APPEND startrack_conffiles "${startrack_config_dir}/sensors/${name}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/package/conffiles "${startrack_conffiles}")

# ---------------------------------------------------------------- documentation
set(startrack_doc_dir ${CMAKE_INSTALL_DATADIR}/doc/startrack)
file(GLOB startrack_docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${startrack_docs}
              ${PROJECT_SOURCE_DIR}/deploy/debian/copyright
        DESTINATION ${startrack_doc_dir})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/README.md DESTINATION ${startrack_doc_dir}
        RENAME README.deploy.md)
# Debian wants the changelog compressed, reproducibly (gzip -n: no name, no time stamp).
set(startrack_changelog_gz ${PROJECT_BINARY_DIR}/package/changelog.gz)
add_custom_command(OUTPUT ${startrack_changelog_gz}
  COMMAND gzip -9nc ${PROJECT_SOURCE_DIR}/deploy/debian/changelog > ${startrack_changelog_gz}
  DEPENDS ${PROJECT_SOURCE_DIR}/deploy/debian/changelog VERBATIM)
install(FILES ${startrack_changelog_gz} DESTINATION ${startrack_doc_dir})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/bash-completion/startrack
              ${PROJECT_SOURCE_DIR}/deploy/bash-completion/startrackd
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)

# ---------------------------------------------------------------- man pages (help2man)
# From each program's --help, with the installed defaults: STARTRACK_STATE_DIR is unset so the
# pages name /var/lib/startrack. The helper executables are documented through the subcommand
# they implement (`startrack-calibrate calibrate --help`).
find_program(STARTRACK_HELP2MAN help2man)
set(startrack_man_pages)
function(startrack_man_page name section target summary)
  set(page ${PROJECT_BINARY_DIR}/package/man/${name}.${section})
  set(program $<TARGET_FILE:${target}>)
  set(wrapper)
  if(ARGN)
    # help2man runs `PROG --help`: a wrapper adds the subcommand word.
    set(wrapper ${PROJECT_BINARY_DIR}/package/man/bin/${name})
    file(GENERATE OUTPUT ${wrapper}
         CONTENT "#!/bin/sh\nexec '${program}' ${ARGN} \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                          WORLD_READ WORLD_EXECUTE)
    set(program ${wrapper})
  endif()
  add_custom_command(OUTPUT ${page}.gz
    COMMAND ${CMAKE_COMMAND} -E env --unset=STARTRACK_STATE_DIR
            ${STARTRACK_HELP2MAN} --no-info --no-discard-stderr --section=${section}
            --version-string=${PROJECT_VERSION} --name=${summary} --output=${page} ${program}
    COMMAND gzip -9nf ${page}
    DEPENDS ${target} VERBATIM)
  set(startrack_man_pages ${startrack_man_pages} ${page}.gz PARENT_SCOPE)
  install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endfunction()
if(STARTRACK_HELP2MAN)
  startrack_man_page(startrack 1 startrack
    "star-sensor attitude for ships: catalog, simulation, extraction, identification, solve")
  startrack_man_page(startrack-calibrate 1 startrack-calibrate
    "calibrate the star sensor model against the stars (startrack calibrate)" calibrate)
  startrack_man_page(startrack-monitor 1 startrack-monitor
    "print startrackd's DDS output live (startrack monitor)" monitor)
  startrack_man_page(startrack-fakecam 1 startrack-fakecam
    "GigE Vision camera simulator on 127.0.0.1 (startrack fakecam)" fakecam)
  startrack_man_page(startrack-status 1 startrack-status
    "one-shot health and calibration state of every sensor on DDS (startrack status)" status)
  startrack_man_page(startrack-calibration 1 startrack-calibration
    "list, show and roll back startrackd's calibrations (startrack calibration)" calibration)
  startrack_man_page(startrackd 8 startrackd "star-sensor attitude service on DDS")
else()
  message(STATUS "help2man not found (Debian package help2man): no man pages, no package")
endif()

# Everything the package holds that a build makes: `cmake --build build --target
# startrack_package_contents` (scripts/package.sh) builds nothing else.
add_custom_target(startrack_package_contents ALL
  DEPENDS ${startrack_man_pages} ${startrack_changelog_gz})
add_dependencies(startrack_package_contents startrack startrackd)
# cpack installs what is built; it does not build the whole tree (tests, benchmarks) first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

# ---------------------------------------------------------------- the Debian package
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME startrack)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
set(CPACK_PACKAGE_CONTACT "startrack maintainers <maintainers@users.noreply.startrack.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "star-sensor attitude service for ships (DDS)")
set(CPACK_PACKAGE_DESCRIPTION
  "startrackd takes frames from a GigE Vision star camera (or its built-in
sky simulator), finds and identifies the stars against a catalog, solves
the attitude of the ship's base in ICRS with a calibrated sensor model and
publishes it with its covariance on DDS; a calibration request on DDS
refits the sensor model against the stars. The startrack command-line tool
builds the catalog and the pattern database, simulates, extracts, solves,
calibrates and monitors. Runs as the systemd service startrackd
(startrackd@NAME for several sensors on one host).")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Depends: the shared libraries (dpkg-shlibdeps), the catalog's source (first start) and
# systemd (units, systemd-sysusers and systemd-tmpfiles in postinst).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "stellarium-data, systemd")
# The epoch correction of the catalog (without it: high-proper-motion stars flagged suspect).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "kstars-data")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cyclonedds-tools")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/deploy/debian/postinst
  ${PROJECT_SOURCE_DIR}/deploy/debian/prerm
  ${PROJECT_SOURCE_DIR}/deploy/debian/postrm
  ${PROJECT_BINARY_DIR}/package/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
  OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_WARN_ON_ABSOLUTE_INSTALL_DESTINATION OFF)
include(CPack)
