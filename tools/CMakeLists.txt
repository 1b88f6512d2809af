# tools/: the `lsre` command (DESIGN.md section 2). Each subcommand has its own
# file; main.cpp only parses the command line and dispatches.
add_executable(lsre
  lsre/main.cpp
  lsre/bench_scheduler.cpp
  lsre/progress_line.cpp)
target_include_directories(lsre PRIVATE lsre)
target_link_libraries(lsre PRIVATE lsre::rt CLI11::CLI11 lsre::project_flags)
