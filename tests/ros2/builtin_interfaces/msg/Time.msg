# ROS 2's builtin_interfaces/msg/Time, restated for the interface check:
# Debian 12 has rosidl but no builtin_interfaces package. lsre's messages
# stamp with it, so their DDS types include its DDS type.
int32 sec
uint32 nanosec
