# Where `cmake --install` and the Debian package put lsre: every destination
# is relative to the install prefix (GNUInstallDirs), and the files that name
# other installed files (the unit, lsred.toml) are rewritten at configure
# time with the configured paths. The sources state the Debian layout (prefix
# /usr, /etc, /var), which is what `make build` configures; a package build
# configures the same (-DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc
# -DCMAKE_INSTALL_LOCALSTATEDIR=/var, as Debian's tooling passes).

# The folder of lsre's own data under the data directory: the reference
# model, the IDL and the ROS 2 interface package.
set(LSRE_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/lsre)
set(LSRE_INSTALL_CONFDIR ${CMAKE_INSTALL_SYSCONFDIR}/lsre)

# Copies SOURCE to OUTPUT with the Debian layout's paths replaced by the
# configured ones.
function(lsre_write_with_install_paths source output)
  file(READ ${source} text)
  string(REPLACE "/var/lib/lsre/model.safetensors"
    "${CMAKE_INSTALL_FULL_DATADIR}/lsre/models/lsre-v1.safetensors" text "${text}")
  string(REPLACE "/usr/sbin/" "${CMAKE_INSTALL_FULL_SBINDIR}/" text "${text}")
  string(REPLACE "/usr/share/doc/lsre/" "${CMAKE_INSTALL_FULL_DOCDIR}/" text "${text}")
  string(REPLACE "/etc/lsre/" "${CMAKE_INSTALL_FULL_SYSCONFDIR}/lsre/" text "${text}")
  # Written only when it changes (the unit holds '@', so not file(CONFIGURE)).
  set(old "")
  if(EXISTS ${output})
    file(READ ${output} old)
  endif()
  if(NOT old STREQUAL text)
    file(WRITE ${output} "${text}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${source})
endfunction()
