#!/bin/sh
# Each message of the ROS 2 interface package, as rosidl translated it,
# against lsred's own IDL (daemon/idl) field by field and constant by constant.
# Usage: check-interfaces.sh TRANSLATED_DIR DAEMON_IDL_DIR
set -eu
translated=$1 daemon_idl=$2
compare() { /usr/bin/python3 "$(dirname "$0")/ros_interfaces.py" compare "$@"; }
status=0
for message in SemanticRisk Health RecordRequest; do
  compare "$translated/ros/lsre/msg/$message.idl" "$daemon_idl/$message.idl" || status=1
done
compare "$translated/ros/builtin_interfaces/msg/Time.idl" "$daemon_idl/Time.idl" || status=1
exit $status
