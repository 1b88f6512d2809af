# Benchmarks of rt/ (Google Benchmark). Built with everything so they cannot
# rot; run by the `bench` target, never by ctest (timings are not tests).
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: no bench target (install libbenchmark-dev)")
  return()
endif()

add_executable(rt_bench rt_bench.cpp)
target_link_libraries(rt_bench PRIVATE lsre::rt benchmark::benchmark lsre::project_flags)
if(Boost_FOUND)
  target_compile_definitions(rt_bench PRIVATE LSRE_BENCH_WITH_BOOST=1)
  target_link_libraries(rt_bench PRIVATE Boost::headers)
endif()

add_custom_target(bench
  COMMAND rt_bench --benchmark_counters_tabular=true
  DEPENDS rt_bench
  USES_TERMINAL
  COMMENT "rt benchmarks: SPSC throughput and round trip, PeriodicTask wake-up jitter")
