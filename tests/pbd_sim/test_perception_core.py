"""
The perception core on its own (no pybullet: runs on NumPy 1.26 too).

A recorded frame of the world's camera read against its truth, bad calibrations and images
refused.

The frame (tests/pbd_sim/data/perception-frame.npz) is a none-preset render with
three blocks on places; test_perception.py checks that it is what the world renders.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.perception import Calibration, perceive, SEEN_ATTRIBUTES

FRAME_FILE = Path(__file__).parent / "data" / "perception-frame.npz"


@pytest.fixture(scope="module")
def recorded():
    data = np.load(FRAME_FILE)
    return (data["rgb"], data["depth"], Calibration(data["k"], 640, 480, data["pose"]),
            json.loads(str(data["truth"])))


def test_the_recorded_frame_is_read_right(recorded):
    rgb, depth, cal, truth = recorded
    seen = perceive(rgb, depth, cal)
    assert sorted(s.kind for s in seen) == sorted(t["kind"] for t in truth)
    for t in truth:
        where = np.array(t["position"])
        s = min((s for s in seen if s.kind == t["kind"]),
                key=lambda s: np.hypot(*(np.array(s.position[:2]) - where[:2])))
        assert np.hypot(*(np.array(s.position[:2]) - where[:2])) < 0.004
        assert s.reading() == {a: t["attributes"][a] for a in SEEN_ATTRIBUTES}
        for a in SEEN_ATTRIBUTES:
            values = (mt.BLOCK_VALUES if t["kind"] == "block" else mt.PLACE_VALUES)[a]
            assert set(s.hypotheses[a]) == set(values)
            assert np.isclose(sum(s.hypotheses[a].values()), 1.0)
    assert perceive(rgb, depth, cal) == seen
    # blocks first, then places, each top to bottom
    assert [s.kind for s in seen] == ["block"] * 5 + ["place"] * 4
    rows = [s.bbox[1] for s in seen]
    assert rows[:5] == sorted(rows[:5]) and rows[5:] == sorted(rows[5:])


# the nominal camera's numbers, written out (this module imports no pybullet side)
K = np.array([[600.0, 0, 319.5], [0, 600.0, 239.5], [0, 0, 1]])
POSE = np.array([[0.0, -1, 0, 0.455], [-1, 0, 0, -0.09], [0, 0, -1, 0.65], [0, 0, 0, 1]])


@pytest.mark.parametrize("k,width,height,pose,message", [
    (np.diag([0.0, 600, 1]), 640, 480, POSE, "focal lengths must be positive"),
    (np.diag([600, -600, 1]), 640, 480, POSE, "focal lengths must be positive"),
    (K.ravel()[:8], 640, 480, POSE, "must have 9 numbers"),
    (np.where(K == 600, np.nan, K), 640, 480, POSE, "not finite"),
    (K, 0, 480, POSE, "width must be 1 to"),
    (K, 640, 10 ** 6, POSE, "height must be 1 to"),
    (K, 640.5, 480, POSE, "width must be an integer"),
    (K, 640, 480, POSE * 2, "rigid transform"),
    (K, 640, 480, np.eye(3), "must have 16 numbers"),
    (K, 640, 480, np.where(POSE == 0.65, np.inf, POSE), "not finite"),
    (np.array([[600, 0, 320], [0, 600, 240], [0, 0, 2]]), 640, 480, POSE, "0 0 1"),
    ("600", 640, 480, POSE, "must have 9 numbers"),
])
def test_a_bad_calibration_is_refused_with_its_reason(k, width, height, pose, message):
    with pytest.raises(ValueError, match=message):
        Calibration.from_camera_info(k, width, height, pose)


def test_an_image_that_does_not_fit_the_calibration_is_refused():
    cal = Calibration(K, 640, 480, POSE)
    rgb = np.zeros((480, 640, 3), np.uint8)
    with pytest.raises(ValueError, match="480 x 640 x 3 uint8"):
        perceive(rgb[:, :320], None, cal)
    with pytest.raises(ValueError, match="uint8"):
        perceive(rgb.astype(np.float32), None, cal)
    with pytest.raises(ValueError, match="depth image must be 480 x 640"):
        perceive(rgb, np.zeros((480, 639), np.float32), cal)
    with pytest.raises(TypeError, match="Calibration"):
        perceive(rgb, None, {"k": K})
    # an empty table is no object at all, with or without depth
    assert perceive(np.full((480, 640, 3), 180, np.uint8), None, cal) == []
    assert perceive(np.full((480, 640, 3), 180, np.uint8),
                    np.full((480, 640), 0.65, np.float32), cal) == []
