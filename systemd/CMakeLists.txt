# systemd/: the unit and the user it runs as. The unit names lsred and its
# configuration by their configured install paths.
lsre_write_with_install_paths(lsred.service ${CMAKE_CURRENT_BINARY_DIR}/lsred.service)
# systemd's own folders under the prefix (/usr/lib/... for prefix /usr), not LIBDIR.
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lsred.service DESTINATION lib/systemd/system)
install(FILES lsre-sysusers.conf DESTINATION lib/sysusers.d RENAME lsre.conf)
