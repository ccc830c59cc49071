"""
Between :mod:`pbd_sim.matching_task` scenes and ``pbd_msgs/Scene`` messages.

Also any message to and from plain JSON data (:func:`msg_to_data`, :func:`msg_from_data`),
for the nodes that keep messages in their session's state file.
"""
from __future__ import annotations

import importlib
import re

from geometry_msgs.msg import Point, Pose, Quaternion

from pbd_msgs.msg import Attribute, Scene as SceneMsg, SceneObject as SceneObjectMsg

from ..matching_task import Scene, SceneObject

_KIND = {"block": SceneObjectMsg.KIND_BLOCK, "place": SceneObjectMsg.KIND_PLACE}
_KIND_NAME = {v: k for k, v in _KIND.items()}


def pose_msg(position, orientation=(0.0, 0.0, 0.0, 1.0)) -> Pose:
    x, y, z = (tuple(position) + (0.0,))[:3]
    qx, qy, qz, qw = orientation
    return Pose(position=Point(x=float(x), y=float(y), z=float(z)),
                orientation=Quaternion(x=float(qx), y=float(qy), z=float(qz), w=float(qw)))


def scene_to_msg(scene: Scene, poses: dict | None = None) -> SceneMsg:
    """Build a Scene message; ``poses`` maps object ids to (position[, quaternion])."""
    poses = poses or {}

    def obj(o: SceneObject) -> SceneObjectMsg:
        pose = poses.get(o.id)
        return SceneObjectMsg(
            id=o.id, kind=_KIND[o.kind],
            pose=pose_msg(*pose) if pose is not None else Pose(),
            attributes=[Attribute(name=k, value=v) for k, v in o.attributes.items()])

    return SceneMsg(scene_id=scene.scene_id, seed=int(scene.seed),
                    blocks=[obj(b) for b in scene.blocks], places=[obj(q) for q in scene.places])


def received_scene(msg: SceneMsg, logger, what: str = "scene") -> Scene | None:
    """
    Return the Scene of an incoming message, or None for a malformed one.

    A malformed one is ignored after logging why (a node's subscription callback must not raise on
    bad input).
    """
    try:
        return scene_from_msg(msg)
    except ValueError as err:
        logger.error(f"ignoring malformed {what} {msg.scene_id!r}: {err}")
        return None


def scene_from_msg(msg: SceneMsg) -> Scene:
    """Return the library Scene of a message; ValueError says what is wrong with a bad one."""
    def obj(m: SceneObjectMsg, expected: str) -> SceneObject:
        kind = _KIND_NAME.get(m.kind)
        if kind != expected:
            raise ValueError(f"object {m.id!r} has kind {m.kind}, expected a {expected}")
        return SceneObject(m.id, kind, {a.name: a.value for a in m.attributes})

    return Scene(msg.scene_id, int(msg.seed), tuple(obj(b, "block") for b in msg.blocks),
                 tuple(obj(q, "place") for q in msg.places))


_ELEMENT = re.compile(r"^(?:sequence<)?([^<>\[\]]+?)(?:, \d+)?>?(?:\[\d*\])?$")


def msg_to_data(msg):
    """Return ``msg`` as JSON data: a message is a dict of its fields, an array a list."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: msg_to_data(getattr(msg, name))
                for name in msg.get_fields_and_field_types()}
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
    for name, type_name in cls.get_fields_and_field_types().items():
        if name not in data:
            continue
        value, nested = data[name], _message_class(type_name)
        if nested is not None:
            value = ([msg_from_data(nested, v) for v in value] if isinstance(value, list)
                     else msg_from_data(nested, value))
        setattr(msg, name, value)
    return msg
