# tests/rt/: rt's suites (label rt: the Makefile's test-tsan runs them under ThreadSanitizer).
add_executable(rt_tests
  allocation_counter_test.cpp
  fixed_arena_test.cpp
  latency_histogram_test.cpp
  overwriting_ring_test.cpp
  periodic_task_test.cpp
  process_setup_test.cpp
  seqlock_test.cpp
  spsc_ring_test.cpp
  triple_buffer_test.cpp
  watchdog_test.cpp)
target_link_libraries(rt_tests PRIVATE lsre::rt lsre_allocation_counter GTest::gtest_main lsre::project_flags)
gtest_discover_tests(rt_tests PROPERTIES LABELS rt DISCOVERY_TIMEOUT 60)
