# hal/: the vehicle as the daemon sees it (docs/architecture.md section 2). Two libraries,
# so that the CAN side, which the SocketCAN VM test boots without OpenCV, has
# no camera dependencies:
#   lsre::hal_can     CAN frames, SocketCAN, candump logs, DBC, ego state
#   lsre::hal_camera  camera sources and health (OpenCV)
#   lsre::hal         both
# May use rt/ only.
add_library(lsre_hal_can
  src/can_error_frame.cpp
  src/can_receiver.cpp
  src/candump_log.cpp
  src/candump_replay.cpp
  src/dbc_codec.cpp
  src/dbc_parser.cpp
  src/ego_state.cpp
  src/physical_unit.cpp
  src/socketcan.cpp)
add_library(lsre::hal_can ALIAS lsre_hal_can)
target_include_directories(lsre_hal_can PUBLIC include)
target_link_libraries(lsre_hal_can PUBLIC lsre::rt PRIVATE lsre::project_flags)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
add_library(lsre_hal_camera
  src/camera_health.cpp
  src/camera_thread.cpp
  src/frame_history.cpp
  src/image_decoding.cpp
  src/image_directory_source.cpp
  src/publish_image.cpp
  src/video_capture_source.cpp)
add_library(lsre::hal_camera ALIAS lsre_hal_camera)
target_include_directories(lsre_hal_camera PUBLIC include)
target_link_libraries(lsre_hal_camera PUBLIC lsre::rt
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio lsre::project_flags)
target_include_directories(lsre_hal_camera SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(lsre_hal INTERFACE)
add_library(lsre::hal ALIAS lsre_hal)
target_link_libraries(lsre_hal INTERFACE lsre::hal_can lsre::hal_camera)
