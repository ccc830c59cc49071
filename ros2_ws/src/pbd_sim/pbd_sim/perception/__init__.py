"""
Perception: every block and place of a camera frame, from pixels and calibration only.

The plain-Python core of the perception node (no rclpy, no pybullet, no world: the
architecture test holds it to that). :func:`perceive` takes an RGB image, a depth image
(or None) and a :class:`Calibration`, and returns one :class:`SeenObject` per block and
place: its kind, pixel box, table position and a calibrated score for every value of the
five attributes of Table I that have a look (:data:`SEEN_ATTRIBUTES`).
"""
from .calibration import Calibration
from .detect import perceive, read_features, Reading, SeenObject
from .scores import SEEN_ATTRIBUTES

__all__ = ["Calibration", "perceive", "read_features", "Reading", "SeenObject",
           "SEEN_ATTRIBUTES"]
