# Installation (`cmake --install build [--prefix P]`) and the .deb (`cpack` in the build tree):
# the binary, the web page, the ready study specs, the man page, the systemd unit and its
# settings file. Included from the top-level CMakeLists.txt (CPack wants the top level).
include(GNUInstallDirs)

install(TARGETS wetsweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The web page is built by web/build.sh (npm), not by CMake: installing needs it built.
set(WETSWEEP_WEB_DIST ${CMAKE_SOURCE_DIR}/web/dist)
install(CODE "
  if(NOT EXISTS \"${WETSWEEP_WEB_DIST}/index.html\")
    message(FATAL_ERROR \"the web page is not built: no ${WETSWEEP_WEB_DIST}/index.html (run: bash web/build.sh)\")
  endif()")
install(DIRECTORY ${WETSWEEP_WEB_DIST}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/wetsweep/web)

file(GLOB WETSWEEP_STUDY_SPECS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/studies/*.json)
install(FILES ${WETSWEEP_STUDY_SPECS} ${CMAKE_SOURCE_DIR}/studies/SPEC.md
  DESTINATION ${CMAKE_INSTALL_DATADIR}/wetsweep/studies)

# The man page, from the binary's help text at build time.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(WETSWEEP_MAN ${CMAKE_BINARY_DIR}/wetsweep.1)
  add_custom_command(OUTPUT ${WETSWEEP_MAN} ${WETSWEEP_MAN}.gz
    COMMAND bash ${CMAKE_SOURCE_DIR}/packaging/make_manpage.sh $<TARGET_FILE:wetsweep> ${WETSWEEP_MAN}
    COMMAND gzip -9 -n -f -k ${WETSWEEP_MAN}
    DEPENDS wetsweep ${CMAKE_SOURCE_DIR}/packaging/make_manpage.sh ${CMAKE_SOURCE_DIR}/packaging/manpage.h2m
    COMMENT "Man page wetsweep.1 from wetsweep --help")
  add_custom_target(manpage ALL DEPENDS ${WETSWEEP_MAN}.gz)
  install(FILES ${WETSWEEP_MAN}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(WARNING "help2man not found: no man page is built or installed (bash scripts/setup.sh installs it)")
endif()

# The unit names the binary by its installed path, and /etc is /etc only under the prefix
# /usr (as GNUInstallDirs has it): both are settled at install time, where cpack's prefix
# (/usr) and a `cmake --install --prefix P` are known.
install(CODE "
  set(WETSWEEP_INSTALL_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(WETSWEEP_INSTALL_ETCDIR /etc)
  else()
    set(WETSWEEP_INSTALL_ETCDIR \"\${CMAKE_INSTALL_PREFIX}/etc\")
  endif()
  configure_file(\"${CMAKE_SOURCE_DIR}/packaging/wetsweep.service.in\" \"${CMAKE_BINARY_DIR}/packaging/wetsweep.service\" @ONLY)
  file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\" TYPE FILE
    FILES \"${CMAKE_BINARY_DIR}/packaging/wetsweep.service\")
  # It may hold the API token: readable by root alone (systemd reads it as root).
  file(INSTALL DESTINATION \"\${WETSWEEP_INSTALL_ETCDIR}/default\" TYPE FILE PERMISSIONS OWNER_READ OWNER_WRITE
    FILES \"${CMAKE_SOURCE_DIR}/packaging/wetsweep.default\" RENAME wetsweep)")

# The .deb: `cpack` in the build tree (or `cpack --config build/CPackConfig.cmake -B DIR`).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME wetsweep)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "parameter sweeps and phase boundaries of sheared wet granular matter")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "wetsweep measures the critical shear force F_ex of wet granular beds with its own
event-driven molecular dynamics engine, over grids of study parameters. Its daemon keeps
every run in SQLite, resumes after any stop, serves an HTTP/JSON API and a web page, and
can hand its runs to Slurm. The package installs the daemon as the systemd service
wetsweep.service (store in /var/lib/wetsweep, settings in /etc/default/wetsweep).")
set(WETSWEEP_DEB_MAINTAINER "wetsweep maintainers <maintainers@users.noreply.wetsweep.example>"
  CACHE STRING "Maintainer field of the .deb")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${WETSWEEP_DEB_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# Depends: from the libraries the binary links, as dpkg-shlibdeps reads them.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "slurm-client")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_SOURCE_DIR}/packaging/debian/postinst
  ${CMAKE_SOURCE_DIR}/packaging/debian/prerm
  ${CMAKE_SOURCE_DIR}/packaging/debian/postrm
  ${CMAKE_SOURCE_DIR}/packaging/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
