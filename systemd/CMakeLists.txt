# systemd/: the unit and the user it runs as, installed by `cmake --install`.
install(FILES lsred.service DESTINATION lib/systemd/system)
install(FILES lsre-sysusers.conf DESTINATION lib/sysusers.d RENAME lsre.conf)
