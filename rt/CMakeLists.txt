# rt/: real-time primitives (docs/architecture.md section 2). std only.
add_library(lsre_rt
  src/fixed_arena.cpp
  src/interruptible_sleep.cpp
  src/latency_histogram.cpp
  src/monotonic_clock.cpp
  src/periodic_task.cpp
  src/process_setup.cpp
  src/watchdog.cpp)
add_library(lsre::rt ALIAS lsre_rt)
target_include_directories(lsre_rt PUBLIC include)
target_link_libraries(lsre_rt PUBLIC Threads::Threads PRIVATE lsre::project_flags)
