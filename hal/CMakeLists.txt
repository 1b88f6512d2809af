# hal/: the vehicle as the daemon sees it (DESIGN.md section 2): today the DBC
# parser and signal codec; cameras, SocketCAN and candump logs to come. May use rt/ only.
add_library(lsre_hal
  src/dbc_codec.cpp
  src/candump_log.cpp
  src/dbc_parser.cpp
  src/ego_state.cpp)
add_library(lsre::hal ALIAS lsre_hal)
target_include_directories(lsre_hal PUBLIC include)
target_link_libraries(lsre_hal PUBLIC lsre::rt PRIVATE lsre::project_flags)
