# Unit file, sysusers and tmpfiles snippets for pickvisiond.
include(GNUInstallDirs)
set(PV_DAEMON_PATH ${CMAKE_INSTALL_FULL_BINDIR}/pickvisiond)
set(PV_DOC_DIR ${CMAKE_INSTALL_FULL_DOCDIR})
configure_file(pickvisiond.service.in ${CMAKE_CURRENT_BINARY_DIR}/pickvisiond.service @ONLY)
set(PV_SYSTEMD_UNIT_DIR lib/systemd/system CACHE STRING "Where the unit file is installed (relative to the prefix)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pickvisiond.service DESTINATION ${PV_SYSTEMD_UNIT_DIR})
install(FILES pickvision.sysusers DESTINATION lib/sysusers.d RENAME pickvision.conf)
install(FILES pickvision.tmpfiles DESTINATION lib/tmpfiles.d RENAME pickvision.conf)
