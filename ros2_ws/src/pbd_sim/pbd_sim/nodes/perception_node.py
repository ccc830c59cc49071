"""
The perception node: finds every block and place in the camera's frames, from pixels.

It reads only the camera: ``camera/image_raw`` (rgb8), ``camera/depth`` (32FC1, metres),
``camera/camera_info`` (the intrinsics) and the latched ``camera/mount`` (the camera's
pose in the table frame). Never the scene, the placements or the simulator: the same
frames played from a bag, with no world running, give the same detections
(tests/graph/test_perception_node.py).

A frame is an image and a depth image with the same stamp. For each one it publishes
one ``pbd_msgs/Detections`` on ``detections``, stamped with the frame's stamp and
frame_id: per object a tracking id (:mod:`pbd_sim.perception.tracking`, stable across
frames), the kind, the pixel box, the table position and a score for every value of
every attribute that has a look (:func:`pbd_sim.perception.perceive`, the plain-Python
core; this node only adapts it). A frame that comes before any calibration waits for
one (at most :data:`HELD_FRAMES` frames wait).

Refused with a WARN on ``/pbd/status`` and ``/diagnostics`` (the node stays up, and
keeps its last good calibration): an image in an unsupported encoding; an image whose
step, width and height disagree with its data length; an empty image; one larger than
``pbd_tools.bounded.IMAGE_SIDE`` a side; a frame of another size than the calibration's;
a CameraInfo with a zero (or not finite) focal length; a mount that is not a pose; a
frame older than one read already (out of order). The same frame again (the world sends
its newest frame to every reader that connects) is passed over quietly.

Parameters
----------
track_distance : float, default 0.06
    Metres an object may move between two frames and keep its tracking id.
track_frames : int, default 5
    Frames a tracked object may go unseen (an arm over it) and keep its id.

"""
from __future__ import annotations

import math
import sys

from geometry_msgs.msg import Point, TransformStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from pbd_msgs.msg import (AttributeReading, BoundingBox2D, Detection, Detections,
                          ObjectHypothesis)
from pbd_tools import graph
from pbd_tools.bounded import (ATTRIBUTES_MAX, DETECTIONS_MAX, HYPOTHESES_MAX, KIND_CHARS,
                               NAME_CHARS, quote)
from pbd_tools.health import Health, OK, WARN
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile, subscribe_stream
from pbd_tools.spin import spin_node

from .camera_msgs import DEPTH32, image_array, mount_matrix, RGB8
from ..perception import Calibration, perceive, SeenObject
from ..perception.scores import SEEN_ATTRIBUTES, VALUES
from ..perception.tracking import Tracker

#: Frames kept while their other half (image or depth) or a calibration is awaited.
HELD_FRAMES = 8

PARAMETERS = (
    Param("track_distance", 0.06, "metres an object may move between frames and keep its id",
          read_only=True, minimum=0.001),
    Param("track_frames", 5, "frames a tracked object may go unseen and keep its id",
          read_only=True, minimum=0),
)


def stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def detection_msg(seen, track_id: str) -> Detection:
    """Return a Detection of one ``SeenObject`` (bounded as the message is)."""
    cx, cy, sx, sy = (float(v) for v in seen.bbox)
    x, y, z = (float(v) for v in seen.position)
    readings = []
    for attribute, scores in list(seen.hypotheses.items())[:ATTRIBUTES_MAX]:
        best = sorted(scores.items(), key=lambda kv: (-kv[1], kv[0]))[:HYPOTHESES_MAX]
        readings.append(AttributeReading(
            attribute=str(attribute)[:NAME_CHARS],
            results=[ObjectHypothesis(class_id=str(value)[:NAME_CHARS], score=float(score))
                     for value, score in best]))
    return Detection(id=track_id, kind=str(seen.kind)[:KIND_CHARS],
                     bbox=BoundingBox2D(center_x=cx, center_y=cy, size_x=sx, size_y=sy),
                     position=Point(x=x, y=y, z=z), attributes=readings)


def seen_object(det: Detection, kinds=("block", "place")) -> SeenObject:
    """
    Return the ``SeenObject`` of a Detection (:func:`detection_msg` backwards).

    ValueError, with the reason, for one that is not a reading of a block or a place: an
    unknown kind, a position that is not finite, an attribute of :data:`SEEN_ATTRIBUTES`
    missing, or a score outside [0, 1].
    """
    if det.kind not in kinds:
        raise ValueError(f"detection {quote(det.id)} has kind {quote(det.kind)}")
    position = (float(det.position.x), float(det.position.y), float(det.position.z))
    box = (float(det.bbox.center_x), float(det.bbox.center_y), float(det.bbox.size_x),
           float(det.bbox.size_y))
    if not all(math.isfinite(v) for v in position + box):
        raise ValueError(f"detection {quote(det.id)} has a position or box that is not finite")
    hypotheses = {}
    for reading in det.attributes:
        scores = {r.class_id: float(r.score) for r in reading.results}
        if not all(0.0 <= v <= 1.0 for v in scores.values()):   # NaN fails too
            raise ValueError(f"detection {quote(det.id)}: a score of "
                             f"{quote(reading.attribute)} is not in [0, 1]")
        hypotheses[reading.attribute] = scores
    for attribute in SEEN_ATTRIBUTES:
        wanted = VALUES[det.kind][attribute]
        if attribute not in hypotheses or any(v not in hypotheses[attribute] for v in wanted):
            raise ValueError(f"detection {quote(det.id)} does not score both values of "
                             f"{attribute}")
        hypotheses[attribute] = {v: hypotheses[attribute][v] for v in wanted}
    return SeenObject(det.kind, box, position, hypotheses)


def calibration_from(info: CameraInfo, table_from_camera) -> Calibration:
    """Return the calibration of a CameraInfo and mount; ValueError for a refused one."""
    return Calibration.from_camera_info(list(info.k), int(info.width), int(info.height),
                                        table_from_camera)


class PerceptionNode(Node):

    def __init__(self, **kwargs):
        super().__init__("perception", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.tracker = Tracker(self.p["track_distance"], self.p["track_frames"])
        self.health = Health(self, hardware_id="camera frames")
        self.info: CameraInfo | None = None       # the last good CameraInfo
        self.mount = None                         # the last good mount (4x4)
        self.calibration: Calibration | None = None
        self.last_read: int | None = None         # stamp (ns) of the newest frame read
        self.held: dict[int, dict] = {}           # stamp -> {"rgb"/"depth": array, "header"}
        self.frames_read = 0
        self.pub = self.create_publisher(Detections, graph.DETECTIONS.name,
                                         profile(graph.DETECTIONS))
        subscribe_stream(self, Image, graph.CAMERA_IMAGE,
                         lambda m: self._on_image(m, "rgb", RGB8))
        subscribe_stream(self, Image, graph.CAMERA_DEPTH,
                         lambda m: self._on_image(m, "depth", DEPTH32))
        subscribe_stream(self, CameraInfo, graph.CAMERA_INFO, self._on_info)
        self.create_subscription(TransformStamped, graph.CAMERA_MOUNT.name, self._on_mount,
                                 profile(graph.CAMERA_MOUNT))
        self.get_logger().info("perception ready: waiting for the camera's calibration")

    # ---------------------------------------------------------------- calibration
    def _on_info(self, msg: CameraInfo) -> None:
        if self.info is not None and _same_intrinsics(msg, self.info):
            return    # with every frame: only a change is news
        self._calibrate(msg, self.mount, "camera_info")

    def _on_mount(self, msg: TransformStamped) -> None:
        try:
            mount = mount_matrix(msg)
        except ValueError as err:
            self.health.report(WARN, "camera mount", f"camera mount refused: {err}; "
                               "keeping the last good calibration")
            return
        self._calibrate(self.info, mount, "camera mount")

    def _calibrate(self, info: CameraInfo | None, mount, what: str) -> None:
        if info is None or mount is None:
            self.info, self.mount = info if info is not None else self.info, mount
            return
        try:
            calibration = calibration_from(info, mount)
        except ValueError as err:
            kept = "keeping the last good one" if self.calibration else "none yet"
            self.health.report(WARN, what, f"{what} refused: {err}; calibration: {kept}")
            return
        self.info, self.mount, self.calibration = info, mount, calibration
        self.health.report(OK, what, f"calibrated: {info.width}x{info.height}, fx "
                           f"{info.k[0]:.1f} fy {info.k[4]:.1f} cx {info.k[2]:.1f} cy "
                           f"{info.k[5]:.1f}")
        self._read_held()

    # ---------------------------------------------------------------- frames
    def _on_image(self, msg: Image, part: str, encoding: str) -> None:
        stamp = stamp_ns(msg.header)
        what = f"{part} frame {msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
        if self.last_read is not None and stamp <= self.last_read:
            if stamp < self.last_read:
                self.health.report(WARN, what, f"{what} refused: out of order (a frame "
                                   f"stamped later was read already)")
            return    # the same frame again: read already
        try:
            pixels = image_array(msg, encoding)
        except ValueError as err:
            self.health.report(WARN, what, f"{what} refused: {err}")
            return
        frame = self.held.setdefault(stamp, {})
        frame[part], frame["header"] = pixels, msg.header
        while len(self.held) > HELD_FRAMES:
            self.held.pop(min(self.held))
        self._read_held()

    def _read_held(self) -> None:
        """Read every held frame that is whole, oldest first, once calibrated."""
        if self.calibration is None:
            return
        for stamp in sorted(self.held):
            frame = self.held[stamp]
            if "rgb" in frame and "depth" in frame:
                del self.held[stamp]
                for older in [s for s in self.held if s < stamp]:
                    del self.held[older]   # its other half will not come before this one
                self._read(stamp, frame)

    def _read(self, stamp: int, frame: dict) -> None:
        header, rgb, depth = frame["header"], frame["rgb"], frame["depth"]
        what = f"frame {header.stamp.sec}.{header.stamp.nanosec:09d}"
        cal = self.calibration
        size = (rgb.shape[1], rgb.shape[0])
        if rgb.shape[:2] != depth.shape or size != (cal.width, cal.height):
            self.health.report(WARN, what, f"{what} refused: image {rgb.shape[1]}x"
                               f"{rgb.shape[0]}, depth {depth.shape[1]}x{depth.shape[0]}, "
                               f"calibration {cal.width}x{cal.height}: the sizes differ")
            return
        self.last_read = stamp
        seen = perceive(rgb, depth, cal)
        kept = seen[:DETECTIONS_MAX]
        ids = self.tracker.update([(s.kind, s.position) for s in kept])
        counts = {kind: sum(s.kind == kind for s in kept) for kind in ("block", "place")}
        status = f"{counts['block']} blocks, {counts['place']} places"
        if len(seen) > len(kept):
            status += f"; {len(seen) - len(kept)} more objects left out"
            self.health.report(WARN, what, f"{what}: {len(seen)} objects; a message holds "
                               f"{DETECTIONS_MAX}")
        self.pub.publish(Detections(header=header, status=status,
                                    detections=[detection_msg(s, i)
                                                for s, i in zip(kept, ids)]))
        self.frames_read += 1
        if self.frames_read == 1:
            self.health.report(OK, what, f"reading frames: {what}: {status}")


def _same_intrinsics(a: CameraInfo, b: CameraInfo) -> bool:
    return (a.width, a.height, list(a.k), list(a.p), a.header.frame_id) == \
        (b.width, b.height, list(b.k), list(b.p), b.header.frame_id)


def main(args=None) -> int:
    return spin_node(PerceptionNode, args)


if __name__ == "__main__":
    sys.exit(main())
