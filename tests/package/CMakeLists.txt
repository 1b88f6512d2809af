# tests/package/: the Debian package.
# The Debian package: cpack, lintian, its contents, lsred --check-config from
# the unpacked tree. It needs the Debian layout that `make configure` gives.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" AND CMAKE_INSTALL_SYSCONFDIR STREQUAL "/etc")
  add_test(NAME package.deb_passes_lintian_and_runs_unpacked
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-package.sh ${PROJECT_BINARY_DIR} package_check)
  set_tests_properties(package.deb_passes_lintian_and_runs_unpacked PROPERTIES LABELS "tools;package" TIMEOUT 300)
else()
  message(WARNING "the Debian package test needs -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc "
    "(make configure passes them): not run in this build folder")
endif()
