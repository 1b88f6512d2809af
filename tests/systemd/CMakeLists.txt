# tests/systemd/: lsred.service as systemd reads it.
# systemd/lsred.service as systemd reads it: verify, and an exposure of at most 3.0.
find_program(SYSTEMD_ANALYZE systemd-analyze)
if(SYSTEMD_ANALYZE)
  add_test(NAME systemd.lsred_service
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-unit.sh ${PROJECT_SOURCE_DIR}/systemd/lsred.service
      $<TARGET_FILE:lsred>)
  set_tests_properties(systemd.lsred_service PROPERTIES LABELS "daemon;systemd")
else()
  message(WARNING "systemd-analyze not found: the lsred.service checks are not run")
endif()
