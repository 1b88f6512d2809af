#!/usr/bin/python3
"""ROS 2 interfaces against lsred's DDS types, through Debian's rosidl parser.

  ros_interfaces.py dds-idl --out DIR PACKAGE/msg/NAME.idl ...
      writes, for each message rosidl translated from a .msg file, the type
      ROS 2 puts on DDS for it (what rmw_cyclonedds publishes): the struct
      PACKAGE::msg::dds_::NAME_, its constants as NAME__CONSTANT, nested
      messages by their own DDS names. DIR/PACKAGE/msg/NAME.idl, so that the
      includes rosidl wrote resolve to the DDS types.

  ros_interfaces.py compare ROS_IDL DAEMON_IDL
      compares a message rosidl translated with daemon/idl's type field by
      field (name, type, array size, in order) and constant by constant,
      prints a line for each, and exits 1 on any difference.

Runs with Debian's /usr/bin/python3, where python3-rosidl puts rosidl_parser.
"""
import argparse
import pathlib
import re
import sys

from rosidl_parser.definition import (AbstractString, Array, BasicType, Message, NamespacedType,
                                      UnboundedString)
from rosidl_parser.parser import parse_idl_string


def read_message(path):
    """The one message of an IDL file; includes are not followed (not needed to read one type)."""
    text = pathlib.Path(path).read_text()
    try:
        content = parse_idl_string(text)
    except Exception as error:  # lark raises many kinds; the file and the reason are what matter
        sys.exit(f"{path}: not an IDL file rosidl can read: {error}")
    messages = content.get_elements_of_type(Message)
    if len(messages) != 1:
        sys.exit(f"{path}: {len(messages)} structs, expected one message")
    return messages[0]


def dds_type_name(namespaces, name):
    """ROS 2's name on DDS of pkg/msg/Name: pkg::msg::dds_::Name_."""
    return "::".join([*namespaces, "dds_", name + "_"])


def element_type_text(type_, ros_side):
    if isinstance(type_, BasicType):
        return type_.typename
    if isinstance(type_, UnboundedString):
        return "string"
    if isinstance(type_, AbstractString):
        sys.exit(f"bounded or wide strings are not used by lsre's messages: {type_}")
    if isinstance(type_, NamespacedType):
        # The daemon's IDL names the DDS type already; a ROS message names the ROS one.
        return dds_type_name(type_.namespaces, type_.name) if ros_side else "::".join(type_.namespaced_name())
    sys.exit(f"a member type lsre's messages do not use: {type_}")


def member_signature(member, ros_side):
    """(name, element type, array size or None): what the CDR layout and type matching depend on."""
    type_ = member.type
    if isinstance(type_, Array):
        return (member.name, element_type_text(type_.value_type, ros_side), type_.size)
    if hasattr(type_, "value_type"):
        sys.exit(f"member {member.name}: sequences are not used by lsre's messages")
    return (member.name, element_type_text(type_, ros_side), None)


def constants_of(message, ros_side):
    """{DDS name: (type, value)}. rosidl keeps a message's constants beside its struct; the daemon's
    IDL declares them in the dds_ module as Name__CONSTANT, which is where ROS 2 puts them on DDS."""
    name = message.structure.namespaced_type.name
    result = {}
    for constant in message.constants:
        dds_name = (name + "__" + constant.name) if ros_side else constant.name
        result[dds_name] = (constant.type.typename, constant.value)
    return result


def daemon_constants(path):
    """The daemon IDL's constants, which rosidl's parser files under their module, not the message."""
    constants = {}
    for match in re.finditer(r"const\s+(\w+)\s+(\w+)\s*=\s*([^;]+);", pathlib.Path(path).read_text()):
        constants[match.group(2)] = (match.group(1), int(match.group(3), 0))
    return constants


def type_text(element, size):
    return element if size is None else f"{element}[{size}]"


def compare(ros_idl, daemon_idl):
    ros = read_message(ros_idl)
    daemon = read_message(daemon_idl)
    ros_type = dds_type_name(ros.structure.namespaced_type.namespaces, ros.structure.namespaced_type.name)
    daemon_type = "::".join(daemon.structure.namespaced_type.namespaced_name())
    differences = 0
    marker = "==" if ros_type == daemon_type else "!="
    differences += marker == "!="
    print(f"type      {ros_type} {marker} {daemon_type}")

    ros_members = [member_signature(m, True) for m in ros.structure.members]
    daemon_members = [member_signature(m, False) for m in daemon.structure.members]
    for index in range(max(len(ros_members), len(daemon_members))):
        left = ros_members[index] if index < len(ros_members) else None
        right = daemon_members[index] if index < len(daemon_members) else None
        same = left == right
        differences += not same
        left_text = f"{left[0]}: {type_text(left[1], left[2])}" if left else "(none)"
        right_text = f"{right[0]}: {type_text(right[1], right[2])}" if right else "(none)"
        print(f"field {index:2d}  {left_text} {'==' if same else '!='} {right_text}")

    ros_constants = constants_of(ros, True)
    idl_constants = daemon_constants(daemon_idl)
    for name in sorted(set(ros_constants) | set(idl_constants)):
        left, right = ros_constants.get(name), idl_constants.get(name)
        same = left == right
        differences += not same
        print(f"constant  {name}: {left or '(none)'} {'==' if same else '!='} {right or '(none)'}")

    print(f"{ros_idl} against {daemon_idl}: {differences} difference(s)")
    return 0 if differences == 0 else 1


def dds_idl_text(source, message):
    namespaced = message.structure.namespaced_type
    includes = re.findall(r'^#include\s+"[^"]+"', pathlib.Path(source).read_text(), re.MULTILINE)
    lines = [f"// The type ROS 2 puts on DDS for {'/'.join(namespaced.namespaced_name())}, written by",
             "// tests/ros2/ros_interfaces.py from rosidl's translation of the .msg file.", *includes, ""]
    indent = ""
    for module in [*namespaced.namespaces, "dds_"]:
        lines.append(f"{indent}module {module} {{")
        indent += "  "
    for constant in message.constants:
        lines.append(f"{indent}const {constant.type.typename} {namespaced.name}__{constant.name} = {constant.value};")
    lines.append(f"{indent}struct {namespaced.name}_ {{")
    for member in message.structure.members:
        type_ = member.type
        if isinstance(type_, Array):
            lines.append(f"{indent}  {element_type_text(type_.value_type, True)} {member.name}[{type_.size}];")
        else:
            lines.append(f"{indent}  {element_type_text(type_, True)} {member.name};")
    lines.append(f"{indent}}};")
    for _ in [*namespaced.namespaces, "dds_"]:
        indent = indent[:-2]
        lines.append(f"{indent}}};")
    return "\n".join(lines) + "\n"


def write_dds_idl(out, sources):
    for source in sources:
        message = read_message(source)
        namespaced = message.structure.namespaced_type
        target = pathlib.Path(out, *namespaced.namespaces, namespaced.name + ".idl")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(dds_idl_text(source, message))
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    dds = commands.add_parser("dds-idl")
    dds.add_argument("--out", required=True)
    dds.add_argument("sources", nargs="+")
    check = commands.add_parser("compare")
    check.add_argument("ros_idl")
    check.add_argument("daemon_idl")
    arguments = parser.parse_args()
    if arguments.command == "dds-idl":
        return write_dds_idl(arguments.out, arguments.sources)
    return compare(arguments.ros_idl, arguments.daemon_idl)


if __name__ == "__main__":
    sys.exit(main())
