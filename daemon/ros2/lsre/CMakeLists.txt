# The ROS 2 interface package of lsred's DDS topics. Built in a ROS 2
# workspace (colcon), not by lsre's own build: see README.md.
cmake_minimum_required(VERSION 3.8)
project(lsre)

find_package(ament_cmake REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/SemanticRisk.msg
  msg/Health.msg
  msg/RecordRequest.msg
  DEPENDENCIES builtin_interfaces)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
