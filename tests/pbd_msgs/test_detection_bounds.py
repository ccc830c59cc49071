"""
The bounds of the Detections messages are those of pbd_tools.bounded, and rosidl holds them.

The .msg files state their bounds (``string<=128``, ``Detection[<=64]``) so that every
reader, ours or another's, knows them; this test holds them to the constants the nodes
use (one home: bounded.py), and shows a longer list cannot be sent.
"""
from __future__ import annotations

from pathlib import Path
import re

import pytest

from pbd_tools import bounded

MSG = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "pbd_msgs" / "msg"
EXPECTED = {
    ("ObjectHypothesis", "class_id"): bounded.NAME_CHARS,
    ("AttributeReading", "attribute"): bounded.NAME_CHARS,
    ("AttributeReading", "results"): bounded.HYPOTHESES_MAX,
    ("Detection", "id"): bounded.ID_CHARS,
    ("Detection", "kind"): bounded.KIND_CHARS,
    ("Detection", "attributes"): bounded.ATTRIBUTES_MAX,
    ("Detections", "detections"): bounded.DETECTIONS_MAX,
    ("Detections", "status"): bounded.TEXT_CHARS,
}


def declared_bounds() -> dict:
    found = {}
    for name in ("ObjectHypothesis", "AttributeReading", "BoundingBox2D", "Detection",
                 "Detections"):
        for line in (MSG / f"{name}.msg").read_text().splitlines():
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            kind, field = line.split()[:2]
            bound = re.search(r"<=(\d+)", kind)
            unbounded = kind == "string" or kind.endswith("[]")
            found[(name, field)] = int(bound[1]) if bound else ("unbounded" if unbounded
                                                                else None)
    return found


def test_every_string_and_list_of_the_detections_is_bounded_as_bounded_py_says():
    declared = declared_bounds()
    assert {k: v for k, v in declared.items() if v is not None} == EXPECTED


def test_a_list_over_its_bound_is_refused_when_serialized():
    # rclpy checks field values only with ROS_PYTHON_CHECK_FIELDS set (off by default
    # in Jazzy); the middleware refuses a sequence over its bound whatever the setting.
    # Strings are cut by the node that builds them (perception_node.detection_msg).
    from pbd_msgs.msg import Detection, Detections
    from rclpy._rclpy_pybind11 import RMWError
    from rclpy.serialization import serialize_message

    serialize_message(Detections(detections=[Detection()] * bounded.DETECTIONS_MAX))
    with pytest.raises(RMWError, match="Failed to serialize"):
        serialize_message(Detections(detections=[Detection()] * (bounded.DETECTIONS_MAX + 1)))
