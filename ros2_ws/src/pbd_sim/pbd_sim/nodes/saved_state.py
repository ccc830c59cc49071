"""
What the sim nodes keep in their session: the ``session`` parameter, messages as JSON.

A node with ``session`` set keeps its durable state in ``state_file(session, "<node>.json")``
(:mod:`pbd_tools.session_folders`); the messages in it are stored as plain JSON data
(:func:`msg_to_data`) and read back as messages (:func:`msg_from_data`).
"""
from __future__ import annotations

import functools
import importlib
import re

from pbd_tools.parameters import Param
from pbd_tools.session_folders import check_session_id


def session_refusal(value: str) -> str | None:
    """Return why ``value`` is not a session id ("" is one: no session), or None."""
    try:
        if value:
            check_session_id(value)
    except ValueError as err:
        return str(err)
    return None


def session_param(node: str) -> Param:
    """Return the read-only ``session`` parameter of ``node`` (module docstring)."""
    return Param("session", "", f"keep the {node}'s state in this session's {node}.json "
                 "('': in memory only)", read_only=True, check=session_refusal)


_ELEMENT = re.compile(r"^(?:sequence<)?([^<>\[\]]+?)(?:, \d+)?>?(?:\[\d*\])?$")


@functools.lru_cache(maxsize=None)
def _fields(cls) -> tuple[tuple[str, type | None], ...]:
    """
    Return ``cls``'s fields: (name, the class of its message elements or None), in order.

    Made once per class: reading the type names again for every message was half of
    :func:`msg_to_data`'s time and three quarters of :func:`msg_from_data`'s (a scene).
    """
    return tuple((name, _message_class(type_name))
                 for name, type_name in cls.get_fields_and_field_types().items())


def msg_to_data(msg):
    """Return ``msg`` as JSON data: a message is a dict of its fields, an array a list."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: msg_to_data(getattr(msg, name)) for name, _ in _fields(type(msg))}
    if isinstance(msg, (list, tuple)) or hasattr(msg, "tolist"):
        return [msg_to_data(v) for v in (msg.tolist() if hasattr(msg, "tolist") else msg)]
    return msg


def _message_class(type_name: str):
    """Return the class of ``pkg/Name`` (None for a primitive type such as ``float64``)."""
    element = _ELEMENT.match(type_name).group(1)
    if "/" not in element:
        return None
    package, name = element.split("/")[0], element.split("/")[-1]
    return getattr(importlib.import_module(f"{package}.msg"), name)


def msg_from_data(cls, data: dict):
    """Return a ``cls`` message with the fields of ``data`` (:func:`msg_to_data`'s inverse)."""
    msg = cls()
    for name, nested in _fields(cls):
        if name not in data:
            continue
        value = data[name]
        if nested is not None:
            value = ([msg_from_data(nested, v) for v in value] if isinstance(value, list)
                     else msg_from_data(nested, value))
        setattr(msg, name, value)
    return msg
