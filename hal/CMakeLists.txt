# hal/: the vehicle as the daemon sees it (DESIGN.md section 2): camera replay
# and health, DBC parsing and the signal codec, candump logs, the ego state.
# SocketCAN and live cameras to come. May use rt/ only.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(lsre_hal
  src/camera_health.cpp
  src/candump_log.cpp
  src/dbc_codec.cpp
  src/dbc_parser.cpp
  src/ego_state.cpp
  src/image_directory_source.cpp)
add_library(lsre::hal ALIAS lsre_hal)
target_include_directories(lsre_hal PUBLIC include)
target_link_libraries(lsre_hal PUBLIC lsre::rt PRIVATE opencv_core opencv_imgproc opencv_imgcodecs lsre::project_flags)
target_include_directories(lsre_hal SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
