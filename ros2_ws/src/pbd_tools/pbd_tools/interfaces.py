"""
ROS 2 interface type strings and the Python classes generated for them.

A type string names an interface as ``<package>/<kind>/<Name>`` with kind ``msg``,
``srv`` or ``action`` (the form ``ros2 topic list -t`` prints and rosbag2 stores).
The classes live in the Python module ``<package>.<kind>``.
"""
from __future__ import annotations

import importlib

from ament_index_python.packages import PackageNotFoundError
from ament_index_python.resources import get_resource

INTERFACE_KINDS = ("msg", "srv", "action")


class InterfaceError(ValueError):
    """A type string that is malformed or names no installed interface."""


def split_type_string(type_string: str) -> tuple[str, str, str]:
    """Split ``pkg/kind/Name`` into its three parts; ``pkg/Name`` means ``pkg/msg/Name``."""
    parts = type_string.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] not in INTERFACE_KINDS:
        raise InterfaceError(
            f"malformed interface type {type_string!r}: expected 'package/msg/Name' "
            f"(or srv/action instead of msg)")
    return parts[0], parts[1], parts[2]


def get_interface_class(type_string: str) -> type:
    """Return the generated Python class of ``type_string`` (e.g. ``pbd_msgs/msg/TaskModel``)."""
    package, kind, name = split_type_string(type_string)
    try:
        module = importlib.import_module(f"{package}.{kind}")
    except ImportError as err:
        raise InterfaceError(
            f"cannot import the interfaces of {package!r} for {type_string!r} ({err}); "
            f"is the workspace sourced?") from None
    cls = getattr(module, name, None)
    if cls is None and kind == "action":
        # A type rosidl derives from an action (ExecuteModel_FeedbackMessage, the type of
        # its feedback topic) lives in the action's own module, beside the action class.
        action = getattr(module, name.partition("_")[0], None)
        cls = getattr(importlib.import_module(action.__module__), name, None) if action else None
    if cls is None:
        raise InterfaceError(f"package {package!r} has no {kind} named {name!r}")
    if not isinstance(cls, type):
        raise InterfaceError(f"{type_string!r} is not an interface class")
    return cls


def type_string_of(obj: object) -> str:
    """Return the type string of a message (or service) instance or class."""
    cls = obj if isinstance(obj, type) else type(obj)
    package, kind = cls.__module__.split(".")[:2]
    return f"{package}/{kind}/{cls.__name__}"


def list_package_interfaces(package: str, kind: str = "msg") -> list[str]:
    """
    Type strings of every ``kind`` interface that ``package`` installs, sorted.

    Read from the ament index resource ``rosidl_interfaces/<package>``, which
    rosidl_generate_interfaces writes (one ``msg/Name.idl`` line per interface; the
    ``.msg``/``.srv`` source lines name the same interfaces again).
    """
    if kind not in INTERFACE_KINDS:
        raise InterfaceError(f"unknown interface kind {kind!r}; expected one of {INTERFACE_KINDS}")
    try:
        content, _ = get_resource("rosidl_interfaces", package)
    except (LookupError, PackageNotFoundError):
        raise InterfaceError(
            f"package {package!r} declares no interfaces in the ament index") from None
    names = set()
    for line in content.splitlines():
        path = line.strip()
        if path.startswith(kind + "/"):
            names.add(path[len(kind) + 1:].rsplit(".", 1)[0])
    return [f"{package}/{kind}/{name}" for name in sorted(names)]
