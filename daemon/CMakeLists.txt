# daemon/: lsred, the on-vehicle service (docs/architecture.md sections 1, 7, 8).
# DDS lives in the DDS link and the publisher only.
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

# interface/: what lsred shows the world, and the one part of daemon/ that
# tools/ may use (docs/architecture.md section 3): the config file it reads,
# the CAN frame it writes, the DDS topics it publishes. The rest of daemon/
# (include/, src/) is lsred's own.
#
# The risk CAN frame, both ends: lsred's encoder and the receiver's E2E
# checks, on their own for a consumer on the bus (risk_frame_receiver.hpp).
add_library(lsre_risk_frame interface/src/risk_frame.cpp interface/src/risk_frame_receiver.cpp)
add_library(lsre::risk_frame ALIAS lsre_risk_frame)
target_include_directories(lsre_risk_frame PUBLIC interface/include)
target_link_libraries(lsre_risk_frame PUBLIC lsre::hal_can lsre::models PRIVATE lsre::project_flags)

# lsred.toml, read strictly (lsred at start-up, lsre inspect, the fuzz harness).
add_library(lsre_daemon_config interface/src/daemon_config.cpp)
add_library(lsre::daemon_config ALIAS lsre_daemon_config)
target_include_directories(lsre_daemon_config PUBLIC interface/include)
target_link_libraries(lsre_daemon_config PUBLIC lsre::hal lsre::config PRIVATE lsre::models lsre::project_flags)

# DDS: the generated C types (compiled without the project's C++ warnings) and
# the publisher/subscriber on Cyclone DDS's C API.
find_package(CycloneDDS 0.10 REQUIRED)
idlc_generate(TARGET lsre_dds_idl
  FILES idl/Time.idl idl/SemanticRisk.idl idl/Health.idl idl/RecordRequest.idl
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/idl
  DEFAULT_EXTENSIBILITY final)
# Private: the generated sources are compiled here once, not in every user.
add_library(lsre_dds_messages STATIC)
target_link_libraries(lsre_dds_messages PRIVATE lsre_dds_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(lsre_dds_messages PUBLIC $<TARGET_PROPERTY:lsre_dds_idl,INTERFACE_INCLUDE_DIRECTORIES>)

add_library(lsre_daemon_dds interface/src/dds_link.cpp)
add_library(lsre::daemon_dds ALIAS lsre_daemon_dds)
target_include_directories(lsre_daemon_dds PUBLIC interface/include)
target_link_libraries(lsre_daemon_dds PUBLIC lsre::models PRIVATE lsre_dds_messages lsre::project_flags)

# lsred's own parts. The core (sensor checks, the tick, the recorder) is free
# of DDS, so that tests drive it without a DDS participant.
add_library(lsre_daemon_core
  src/log.cpp
  src/monitor_tick.cpp
  src/recorder.cpp
  src/recording_spool.cpp
  src/recording_triggers.cpp
  src/recording_writer.cpp
  src/sensor_inputs.cpp)
add_library(lsre::daemon_core ALIAS lsre_daemon_core)
target_include_directories(lsre_daemon_core PUBLIC include)
target_link_libraries(lsre_daemon_core PUBLIC lsre::rt lsre::hal lsre::models lsre::risk_frame lsre::daemon_config
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs lsre::project_flags)
target_include_directories(lsre_daemon_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The node: the publisher thread and the wiring, on top of the core and DDS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(lsre_daemon src/daemon.cpp src/daemon_parts.cpp src/engine_choice.cpp src/report_publisher.cpp)
add_library(lsre::daemon ALIAS lsre_daemon)
target_link_libraries(lsre_daemon PUBLIC lsre::daemon_core lsre::daemon_dds PRIVATE PkgConfig::SYSTEMD lsre::project_flags)
# model.engine = "cuda" | "auto" reaches the CUDA engine only in a CUDA build.
if(LSRE_WITH_CUDA)
  target_link_libraries(lsre_daemon PRIVATE lsre::models_cuda)
  target_compile_definitions(lsre_daemon PRIVATE LSRE_DAEMON_WITH_CUDA=1)
endif()

add_executable(lsred src/main.cpp)
target_link_libraries(lsred PRIVATE lsre::daemon CLI11::CLI11 nlohmann_json::nlohmann_json lsre::project_flags)
target_compile_definitions(lsred PRIVATE LSRED_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/lsre/lsred.toml")
install(TARGETS lsred RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
# The definition of every DDS field, for subscribers of other stacks, and the
# ROS 2 interface package with the same types.
install(DIRECTORY idl/ DESTINATION ${LSRE_INSTALL_DATADIR}/idl)
install(DIRECTORY ros2/lsre DESTINATION ${LSRE_INSTALL_DATADIR}/ros2)
