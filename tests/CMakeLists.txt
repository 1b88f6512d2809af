# tests/: GoogleTest suites run by ctest, and the benchmarks (not run by ctest).
include(GoogleTest)

# Linked as objects, not as a static archive: the interposed malloc must be in
# every test binary whether or not the linker thinks it is needed.
add_library(lsre_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(lsre_allocation_counter PUBLIC support)
target_link_libraries(lsre_allocation_counter PRIVATE lsre::project_flags)

add_executable(rt_tests
  rt/allocation_counter_test.cpp
  rt/fixed_arena_test.cpp
  rt/latency_histogram_test.cpp
  rt/overwriting_ring_test.cpp
  rt/periodic_task_test.cpp
  rt/process_setup_test.cpp
  rt/seqlock_test.cpp
  rt/spsc_ring_test.cpp
  rt/triple_buffer_test.cpp
  rt/watchdog_test.cpp)
target_link_libraries(rt_tests PRIVATE lsre::rt lsre_allocation_counter GTest::gtest_main lsre::project_flags)
gtest_discover_tests(rt_tests PROPERTIES LABELS rt DISCOVERY_TIMEOUT 60)

add_subdirectory(bench)
