# tests/ros2/: the ROS 2 interface package (daemon/ros2/lsre) against lsred's
# DDS types, with Debian's rosidl: its messages field by field against
# daemon/idl, and a Cyclone subscriber built from them alone receiving lsred.
find_program(LSRE_ROSIDL rosidl)
if(NOT LSRE_ROSIDL)
  message(FATAL_ERROR "rosidl not found: run tools/install-dependencies.sh (Debian package rosidl-tools)")
endif()

find_package(CycloneDDS 0.10 REQUIRED)

set(translated ${CMAKE_CURRENT_BINARY_DIR}/translated)
set(package ${PROJECT_SOURCE_DIR}/daemon/ros2/lsre)
set(messages SemanticRisk Health RecordRequest)
set(msg_files)
set(dds_files ${translated}/dds/builtin_interfaces/msg/Time.idl)
foreach(message IN LISTS messages)
  list(APPEND msg_files ${package}/msg/${message}.msg)
  list(APPEND dds_files ${translated}/dds/lsre/msg/${message}.idl)
endforeach()
add_custom_command(OUTPUT ${dds_files}
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/translate.sh ${package} ${translated}
  DEPENDS ${msg_files} translate.sh ros_interfaces.py builtin_interfaces/msg/Time.msg
  COMMENT "rosidl: translating the ROS 2 interface package")

idlc_generate(TARGET lsre_ros2_dds_types
  FILES ${dds_files}
  BASE_DIR ${translated}/dds
  INCLUDES ${translated}/dds
  DEFAULT_EXTENSIBILITY final)

add_executable(ros_typed_subscriber ros_typed_subscriber.cpp)
target_link_libraries(ros_typed_subscriber PRIVATE lsre_ros2_dds_types CycloneDDS::ddsc lsre::project_flags)

add_test(NAME ros2.interface_package_matches_the_daemon_idl
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-interfaces.sh ${translated} ${PROJECT_SOURCE_DIR}/daemon/idl)
set_tests_properties(ros2.interface_package_matches_the_daemon_idl PROPERTIES LABELS "daemon;dds")

add_test(NAME ros2.subscriber_typed_by_the_package_receives_lsred
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-subscriber.sh $<TARGET_FILE:ros_typed_subscriber>
    $<TARGET_FILE:lsre> $<TARGET_FILE:lsred> ${PROJECT_SOURCE_DIR}/config ros2_subscriber_check 229)
set_tests_properties(ros2.subscriber_typed_by_the_package_receives_lsred PROPERTIES LABELS "daemon;dds" TIMEOUT 120)
