"""Between :mod:`pbd_sim.matching_task` scenes and ``pbd_msgs/Scene`` messages."""
from __future__ import annotations

from geometry_msgs.msg import Point, Pose, Quaternion

from pbd_msgs.msg import Attribute, Scene as SceneMsg, SceneObject as SceneObjectMsg
from pbd_tools.bounded import quote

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
        logger.error(f"ignoring malformed {what} {quote(msg.scene_id)}: {err}")
        return None


def scene_from_msg(msg: SceneMsg) -> Scene:
    """Return the library Scene of a message; ValueError says what is wrong with a bad one."""
    def obj(m: SceneObjectMsg, expected: str) -> SceneObject:
        kind = _KIND_NAME.get(m.kind)
        if kind != expected:
            raise ValueError(f"object {quote(m.id)} has kind {m.kind}, expected a {expected}")
        return SceneObject(m.id, kind, {a.name: a.value for a in m.attributes})

    return Scene(msg.scene_id, int(msg.seed), tuple(obj(b, "block") for b in msg.blocks),
                 tuple(obj(q, "place") for q in msg.places))
