"""``ros2msg`` schema text of a message type, built from the installed ``.msg`` files.

The text is the type's own ``.msg`` file followed, for each (transitive) dependency, by a line
of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` file: the layout rosbag2 writes
in MCAP schemas and that Foxglove and ``ros2 bag`` read.
"""

from __future__ import annotations

import os
import re
from functools import cache

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

SCHEMA_ENCODING = "ros2msg"
SEPARATOR = "=" * 80

PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
    # ROS 1 aliases still accepted by rosidl
    "time", "duration",
})

_BOUNDED_STRING = re.compile(r"^w?string<=\d+$")


class SchemaError(Exception):
    """A message type whose definition cannot be found or parsed."""


ACTION_PART = re.compile(r"^(?P<action>.+)_(?P<part>FeedbackMessage|Feedback|Goal|Result)$")
"""The message types rosidl generates for an action (the feedback topic carries
``<Action>_FeedbackMessage``: the goal id and the ``<Action>_Feedback``)."""


def split_type(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type``, ``pkg/action/Action_FeedbackMessage`` or ``pkg/Type`` → (``pkg``,
    ``Type``)."""
    parts = type_name.strip().split("/")
    if len(parts) == 3 and (parts[1] == "msg" or (parts[1] == "action"
                                                  and ACTION_PART.match(parts[2]))):
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f"not a message type name: {type_name!r} (expected pkg/msg/Type)")


@cache
def msg_file_text(package: str, name: str) -> str:
    """The text of ``share/<package>/msg/<name>.msg``."""
    try:
        share = get_package_share_directory(package)
    except PackageNotFoundError as exc:
        raise SchemaError(f"package {package!r} is not in the ament index") from exc
    path = os.path.join(share, "msg", f"{name}.msg")
    action = ACTION_PART.match(name)
    if action is not None and not os.path.exists(path):
        return _action_part_text(share, package, action["action"], action["part"])
    try:
        with open(path, encoding="utf-8") as stream:
            return stream.read()
    except OSError as exc:
        raise SchemaError(f"no message definition {package}/{name} ({path})") from exc


def _action_part_text(share: str, package: str, action: str, part: str) -> str:
    """A message of ``share/<package>/action/<action>.action``, as rosidl generates it."""
    if part == "FeedbackMessage":
        return f"unique_identifier_msgs/UUID goal_id\n{package}/{action}_Feedback feedback\n"
    path = os.path.join(share, "action", f"{action}.action")
    try:
        with open(path, encoding="utf-8") as stream:
            sections = re.split(r"^---[ \t]*$", stream.read(), flags=re.MULTILINE)
    except OSError as exc:
        raise SchemaError(f"no action definition {package}/{action} ({path})") from exc
    if len(sections) != 3:
        raise SchemaError(f"{path}: an action has three parts separated by ---")
    text = sections[("Goal", "Result", "Feedback").index(part)].strip("\n")
    return text + "\n" if text else ""


def field_types(text: str, package: str) -> list[tuple[str, str]]:
    """The non-primitive field types of a ``.msg`` text, as (package, Type), in order.

    A type without a package names one of ``package``. Constants (``TYPE NAME=VALUE``) are
    primitives and so never dependencies."""
    deps: list[tuple[str, str]] = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        base = line.split()[0]
        base = re.sub(r"\[.*\]$", "", base)  # T[], T[3], T[<=3]
        if base in PRIMITIVES or _BOUNDED_STRING.match(base):
            continue
        if "/" in base:
            deps.append(split_type(base))
        elif base == "Header":  # ROS 1 shorthand, still found in old files
            deps.append(("std_msgs", "Header"))
        else:
            deps.append((package, base))
    return deps


def dependencies(type_name: str) -> list[tuple[str, str]]:
    """Every message type ``type_name`` depends on, transitively, depth first, each once."""
    root = split_type(type_name)
    seen: set[tuple[str, str]] = {root}
    order: list[tuple[str, str]] = []

    def visit(package: str, name: str) -> None:
        for dep in field_types(msg_file_text(package, name), package):
            if dep not in seen:
                seen.add(dep)
                order.append(dep)
                visit(*dep)

    visit(*root)
    return order


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` text of ``type_name`` (``pkg/msg/Type``) with its dependencies."""
    package, name = split_type(type_name)
    parts = [msg_file_text(package, name)]
    for dep_package, dep_name in dependencies(type_name):
        body = msg_file_text(dep_package, dep_name)
        parts.append(f"{SEPARATOR}\nMSG: {dep_package}/{dep_name}\n{body}")
    return "\n".join(part if part.endswith("\n") else part + "\n" for part in parts)
