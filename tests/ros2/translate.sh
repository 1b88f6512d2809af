#!/bin/sh
# Debian's rosidl on the ROS 2 interface package: rosidl translates its .msg
# files (and builtin_interfaces/Time, restated here) to IDL in OUT/ros, and
# ros_interfaces.py writes the types ROS 2 puts on DDS for them in OUT/dds.
# Usage: translate.sh PACKAGE_DIR OUT
set -eu
package=$1 out=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$out/ros" "$out/dds"
rosidl translate --to idl -o "$out/ros/lsre" lsre \
  "$package:msg/SemanticRisk.msg" "$package:msg/Health.msg" "$package:msg/RecordRequest.msg" > /dev/null
rosidl translate --to idl -o "$out/ros/builtin_interfaces" builtin_interfaces \
  "$here/builtin_interfaces:msg/Time.msg" > /dev/null
/usr/bin/python3 "$here/ros_interfaces.py" dds-idl --out "$out/dds" "$out"/ros/lsre/msg/*.idl \
  "$out/ros/builtin_interfaces/msg/Time.idl"
