# daemon/: lsred, the on-vehicle service (DESIGN.md sections 1, 7, 8). The
# core (config, the tick, the CAN frame) is a library free of DDS, so tests
# and lsre replay drive it directly; DDS lives in the publisher only.
find_package(tomlplusplus 3 REQUIRED)

add_library(lsre_daemon_core
  src/daemon_config.cpp
  src/risk_frame.cpp
  src/toml_table_reader.cpp)
add_library(lsre::daemon_core ALIAS lsre_daemon_core)
target_include_directories(lsre_daemon_core PUBLIC include)
target_link_libraries(lsre_daemon_core PUBLIC lsre::rt lsre::hal lsre::models PRIVATE tomlplusplus::tomlplusplus lsre::project_flags)
