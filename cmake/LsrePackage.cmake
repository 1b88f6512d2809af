# The Debian package (cpack -G DEB in the build folder): lsre and lsred, the
# reference model, the configuration in /etc/lsre as conffiles, the unit and
# its sysusers.d entry, the IDL and ROS 2 messages, the manual pages. Built
# from a tree configured with the Debian layout (see LsreInstallLayout.cmake);
# tests/package/check-package.sh builds it, runs lintian and starts lsred
# --check-config from the unpacked tree.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lsre)
set(CPACK_PACKAGE_VENDOR "lsre")
set(CPACK_PACKAGE_CONTACT "lsre team <lsre@example.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "on-vehicle semantic-risk monitor (LSRE)")
set(CPACK_PACKAGE_DESCRIPTION
  "lsred reads camera frames and the ego state over CAN and, every 100 ms, runs\n\
a learnt latent classifier and a world-model rollout; it publishes a\n\
hysteresis-filtered risk state and early warnings over DDS and CAN, and never\n\
reports SAFE on missing or broken input. lsre simulates, labels, trains,\n\
evaluates and watches it.")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# systemd-sysusers and systemctl for the maintainer scripts, python3 for the
# plot script of lsre eval (matplotlib only when plots are drawn).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, init-system-helpers (>= 1.54), python3")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib")
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)
set(CPACK_STRIP_FILES ON)

# Maintainer scripts and the conffiles list, with the configured /etc path.
set(lsre_package_dir ${PROJECT_BINARY_DIR}/package)
file(MAKE_DIRECTORY ${lsre_package_dir})
set(lsre_conffiles "")
foreach(file lsred.toml ego.dbc lsre_output.dbc cyclonedds.xml)
  string(APPEND lsre_conffiles "${CMAKE_INSTALL_FULL_SYSCONFDIR}/lsre/${file}\n")
endforeach()
file(WRITE ${lsre_package_dir}/conffiles "${lsre_conffiles}")
foreach(script postinst prerm postrm)
  file(COPY ${PROJECT_SOURCE_DIR}/systemd/debian/${script} DESTINATION ${lsre_package_dir}
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endforeach()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${lsre_package_dir}/conffiles ${lsre_package_dir}/postinst ${lsre_package_dir}/prerm ${lsre_package_dir}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

# What Debian asks of every package: the copyright file and a changelog.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
add_custom_command(OUTPUT ${lsre_package_dir}/changelog.gz
  COMMAND gzip -9 -n -c ${PROJECT_SOURCE_DIR}/systemd/debian/changelog > ${lsre_package_dir}/changelog.gz
  DEPENDS ${PROJECT_SOURCE_DIR}/systemd/debian/changelog)
add_custom_target(lsre_package_changelog ALL DEPENDS ${lsre_package_dir}/changelog.gz)
install(FILES ${lsre_package_dir}/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

include(CPack)
