"""
What the executor sees with ``source:=camera``: the perception node's latest detections.

A ROS adapter (the executor's; the plain core is :mod:`pbd_sim.seen_execution`). It
subscribes ``detections`` (latched), ``camera/camera_info`` and ``camera/mount`` (the
calibration the believed placements need to know a place's footprint) and keeps the
newest of each. :meth:`CameraView.frame_after` waits, up to a bound, for a frame stamped
no earlier than a given stamp (the scene's load, the last placement: the world stamps the
camera's settled frame like the change it shows), so the executor never plans from a
frame of the scene before.
"""
from __future__ import annotations

import threading

from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo

from pbd_msgs.msg import Detections
from pbd_tools import graph
from pbd_tools.protocol import ProtocolError
from pbd_tools.qos import profile, subscribe_latched, subscribe_stream

from .camera_msgs import mount_matrix
from ..perception import Calibration, SeenObject
from ..seen_execution import believed_placements, look


def stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def seen_frame(msg: Detections) -> list[tuple[str, SeenObject]]:
    """Return the (tracking id, SeenObject) pairs of a Detections message."""
    return [(d.id, SeenObject(d.kind, (d.bbox.center_x, d.bbox.center_y, d.bbox.size_x,
                                       d.bbox.size_y),
                              (d.position.x, d.position.y, d.position.z),
                              {r.attribute: {h.class_id: h.score for h in r.results}
                               for r in d.attributes}))
            for d in msg.detections]


class CameraView:
    """The newest detections and calibration, for the node that creates it."""

    def __init__(self, node, callback_group=None):
        self._changed = threading.Condition()
        self.detections: Detections | None = None
        self.info: CameraInfo | None = None
        self.mount = None
        subscribe_latched(node, Detections, graph.DETECTIONS, self._on_detections,
                          callback_group=callback_group)
        subscribe_stream(node, CameraInfo, graph.CAMERA_INFO, self._on_info,
                         callback_group=callback_group)
        node.create_subscription(TransformStamped, graph.CAMERA_MOUNT.name, self._on_mount,
                                 profile(graph.CAMERA_MOUNT), callback_group=callback_group)

    def _on_detections(self, msg: Detections) -> None:
        with self._changed:
            if self.detections is None or (stamp_ns(msg.header.stamp)
                                           >= stamp_ns(self.detections.header.stamp)):
                self.detections = msg
            self._changed.notify_all()

    def _on_info(self, msg: CameraInfo) -> None:
        with self._changed:
            self.info = msg
            self._changed.notify_all()

    def _on_mount(self, msg: TransformStamped) -> None:
        try:
            mount = mount_matrix(msg)
        except ValueError:
            return     # the perception node reports a bad mount; the last good one stays
        with self._changed:
            self.mount = mount
            self._changed.notify_all()

    def calibration(self) -> Calibration:
        info = self.info
        return Calibration.from_camera_info(list(info.k), int(info.width), int(info.height),
                                            self.mount)

    def frame_after(self, stamp, timeout: float, what: str):
        """
        Return (frame, calibration) of the first detections stamped at ``stamp`` or later.

        ProtocolError after ``timeout`` seconds without one (or without a calibration).
        """
        wanted = stamp_ns(stamp)

        def ready() -> bool:
            return (self.detections is not None and self.info is not None
                    and self.mount is not None
                    and stamp_ns(self.detections.header.stamp) >= wanted)
        with self._changed:
            if not self._changed.wait_for(ready, timeout):
                have = ("no detections" if self.detections is None else
                        "no calibration" if self.info is None or self.mount is None else
                        "only older detections")
                raise ProtocolError(f"{what}: no camera frame of it within {timeout:.0f} s "
                                    f"({have}; is the perception node running?)")
            msg = self.detections
        if msg.status and not msg.detections:
            raise ProtocolError(f"{what}: the camera's frame was not read: {msg.status[:200]}")
        try:
            return seen_frame(msg), self.calibration()
        except ValueError as err:
            raise ProtocolError(f"{what}: the camera's calibration is refused: {err}") from None

    def look(self, stamp, sensors, timeout: float, what: str):
        """Join the first frame from ``stamp`` on to ``sensors``: (identities, view)."""
        frame, calibration = self.frame_after(stamp, timeout, what)
        return look(frame, sensors, calibration)

    def believe(self, identities, stamp, truth, timeout: float):
        """
        Return the beliefs of the first frame from ``stamp`` on, next to ``truth``.

        ``truth``: block id -> (place or None, position), as :func:`.execution_msgs.world_truth`.
        """
        frame, calibration = self.frame_after(stamp, timeout, "the executed scene")
        return believed_placements(identities, frame, calibration,
                                   {b: place for b, (place, _) in truth.items()})
