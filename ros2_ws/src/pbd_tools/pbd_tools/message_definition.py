"""
The message definition text and type hash that rosbag2 stores with each topic.

rosbag2 (Jazzy, rosbag2_cpp's LocalMessageDefinitionSource) embeds a *complete*
definition in the ``ros2msg`` encoding: the installed ``share/<pkg>/msg/<Name>.msg``
text of the topic type, then, for each dependency not yet written, a newline, a line of
80 ``=``, a line ``MSG: <dependency>`` and that dependency's .msg text, depth first.
Dependencies are the non-primitive field types of a definition, as spelled in it with
the package added when missing (``geometry_msgs/Pose``, ``pbd_msgs/Attribute``),
visited in sorted order. This module builds the same text from the same files, so a
bag written here carries what ``ros2 bag record`` would have written.

An action's topics carry the types rosidl derives from its .action file
(``pkg/action/<Action>_FeedbackMessage`` on ``<action>/_action/feedback``): their text
is the .action file's section (goal, result, feedback), and the feedback message is
``unique_identifier_msgs/UUID goal_id`` and ``<pkg>/action/<Action>_Feedback feedback``,
as rosidl defines it.

The type hash is the ``RIHS01_...`` type description hash that rosidl generates into
``share/<pkg>/msg/<Name>.json`` (the hash rclpy also announces in discovery); rosbag2
writes it as ``type_description_hash`` in metadata.yaml.
"""
from __future__ import annotations

import json
from pathlib import Path
import re

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError

from .interfaces import InterfaceError, split_type_string

PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string"})
# A field's type at the start of a line, an optional array suffix, then whitespace:
# the pattern rosbag2 uses, so comments ('#') and bounded strings are skipped alike.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_DELIMITER = "=" * 80 + "\n"


def interface_file(type_string: str, suffix: str) -> Path:
    """``share/<pkg>/<kind>/<Name><suffix>`` of an installed interface."""
    package, kind, name = split_type_string(type_string)
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise InterfaceError(f"package {package!r} is not installed "
                             "(no ament index entry)") from None
    path = share / kind / f"{name}{suffix}"
    if not path.is_file():
        raise InterfaceError(f"{type_string} has no installed definition {path}")
    return path


def msg_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, package-qualified, sorted, unique."""
    deps = set()
    for match in _FIELD_TYPE.finditer(text):
        typ = match.group(1)
        if typ in PRIMITIVE_TYPES:
            continue
        deps.add(typ if "/" in typ else f"{package}/{typ}")
    return sorted(deps)


# The messages rosidl derives from Action.action: its three sections, and the feedback
# message (rosidl_parser.definition.Action) that the feedback topic carries.
_ACTION_PARTS = ("Goal", "Result", "Feedback")


def message_text(package: str, name: str) -> str:
    """Return the .msg text of ``package``'s message ``name``, or of one an action derives."""
    base, _, part = name.partition("_")
    if part in (*_ACTION_PARTS, "FeedbackMessage"):
        try:
            action = interface_file(f"{package}/action/{base}", ".action")
        except InterfaceError:
            action = None
        if action is not None:
            if part == "FeedbackMessage":
                return (f"unique_identifier_msgs/UUID goal_id\n"
                        f"{package}/action/{base}_Feedback feedback\n")
            sections = re.split(r"^---[ \t]*\n", action.read_text(encoding="utf-8"),
                                flags=re.M)
            text = sections[_ACTION_PARTS.index(part)] if len(sections) == 3 else ""
            # A relative type in an .action file is a message of the package: spelled
            # with it, so that a reader does not look for it among the actions.
            return re.sub(r"^(\s*)([A-Za-z][A-Za-z0-9_]*)(?=(?:\[[^\]]*\])?\s)",
                          lambda m: m.group(0) if m.group(2) in PRIMITIVE_TYPES
                          else f"{m.group(1)}{package}/{m.group(2)}", text, flags=re.M)
    return interface_file(f"{package}/msg/{name}", ".msg").read_text(encoding="utf-8")


def ros2msg_definition(type_string: str) -> str:
    """Return the complete ``ros2msg`` definition of a message type, as rosbag2 embeds it."""
    seen: set[str] = set()

    def append(dep_type: str) -> str:
        package, _, name = split_type_string(dep_type)
        text = message_text(package, name)
        out = text
        for dep in msg_dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + _DELIMITER + f"MSG: {dep}\n" + append(dep)
        return out

    return append(type_string)


def type_description_hash(type_string: str) -> str:
    """Return the ``RIHS01_<sha256>`` hash of an interface, from rosidl's generated .json."""
    package, kind, name = split_type_string(type_string)
    # an action's derived types are hashed in the action's own .json
    owner = name.partition("_")[0] if kind == "action" else name
    path = interface_file(f"{package}/{kind}/{owner}", ".json")
    wanted = "/".join((package, kind, name))
    for entry in json.loads(path.read_text(encoding="utf-8")).get("type_hashes", []):
        if entry.get("type_name") == wanted:
            return entry["hash_string"]
    raise InterfaceError(f"{path} lists no type hash for {wanted}")
