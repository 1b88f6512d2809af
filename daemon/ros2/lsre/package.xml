<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lsre</name>
  <version>0.1.0</version>
  <description>
    ROS 2 messages of lsred, the lsre semantic-risk monitor: its risk report
    (topic /lsre/semantic_risk, 10 Hz), its health (/lsre/health, 1 Hz) and a
    request to its recorder (/lsre/record_request). lsred publishes them over
    Cyclone DDS with these types' names and layout; a ROS 2 node subscribes
    with this package, no bridge between.
  </description>
  <maintainer email="lsre@example.com">lsre team</maintainer>
  <license>Proprietary</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
