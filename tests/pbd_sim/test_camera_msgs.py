"""
The camera's messages (pbd_sim.nodes.camera_msgs): arrays there and back, and refusals.

The perception node refuses what does not fit through :func:`image_array`; each refusal
names the reason and quotes no more than a prefix of the bad input.
"""
from __future__ import annotations

import numpy as np
import pytest
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from pbd_sim.nodes.camera_msgs import (depth_msg, image_array, image_msg, mount_matrix,
                                       mount_msg)
from pbd_tools.bounded import IMAGE_SIDE

RNG = np.random.default_rng(3)
RGB = RNG.integers(0, 256, (48, 64, 3), dtype=np.uint8)
DEPTH = RNG.uniform(0.5, 1.5, (48, 64)).astype(np.float32)


def test_colour_and_depth_go_there_and_back_exactly():
    header = Header(frame_id="cam")
    img, depth = image_msg(RGB, header), depth_msg(DEPTH, header)
    assert (img.encoding, img.step, img.width, img.height) == ("rgb8", 192, 64, 48)
    assert (depth.encoding, depth.step, depth.is_bigendian) == ("32FC1", 256, 0)
    assert np.array_equal(image_array(img, "rgb8"), RGB)
    assert np.array_equal(image_array(depth, "32FC1"), DEPTH)


def test_padded_rows_and_big_endian_depth_are_read_as_meant():
    padded = np.zeros((48, 200), dtype=np.uint8)
    padded[:, :192] = RGB.reshape(48, 192)
    img = Image(height=48, width=64, encoding="rgb8", step=200, data=padded.tobytes())
    assert np.array_equal(image_array(img, "rgb8"), RGB)
    big = Image(height=48, width=64, encoding="32FC1", step=256, is_bigendian=1,
                data=DEPTH.astype(">f4").tobytes())
    assert np.array_equal(image_array(big, "32FC1"), DEPTH)


@pytest.mark.parametrize("change, words", [
    ({"encoding": "bgr8"}, "encoding 'bgr8' is not supported here; send rgb8"),
    ({"encoding": "x" * 10_000}, "... (10000 characters) is not supported"),
    ({"step": 191}, "step, width and height disagree with the data"),
    ({"height": 47}, "step, width and height disagree with the data"),
    ({"data": b""}, "an empty image"),
    ({"width": 0, "height": 0, "step": 0, "data": b""}, "an empty image (0x0, 0 bytes"),
    ({"width": IMAGE_SIDE + 1}, f"larger than {IMAGE_SIDE} pixels a side"),
])
def test_an_image_that_does_not_fit_is_refused_with_the_reason(change, words):
    img = image_msg(RGB, Header())
    for name, value in change.items():
        setattr(img, name, value)
    with pytest.raises(ValueError) as refused:
        image_array(img, "rgb8")
    assert words in str(refused.value)
    assert len(str(refused.value)) < 300


def test_the_mount_goes_there_and_back_and_a_broken_one_is_refused():
    angle = 0.3
    m = np.eye(4)
    m[:3, :3] = [[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]]
    m[:3, 3] = [0.5, -0.1, 0.9]
    msg = mount_msg(m, Header().stamp, "cam_optical")
    assert (msg.header.frame_id, msg.child_frame_id) == ("table", "cam_optical")
    assert np.allclose(mount_matrix(msg), m)
    msg.transform.rotation.w = 5.0
    with pytest.raises(ValueError, match="not a unit quaternion"):
        mount_matrix(msg)
    msg.transform.translation.x = float("nan")
    with pytest.raises(ValueError, match="not finite"):
        mount_matrix(msg)


def seen_block():
    from pbd_sim.perception import SeenObject
    return SeenObject("block", (100.0, 120.0, 30.0, 31.0), (0.62, 0.17, 0.034),
                      {"background_color": {"red": 0.9, "green": 0.1},
                       "bounding_color": {"red": 0.2, "green": 0.8},
                       "outside_shape": {"cube": 0.99, "cylinder": 0.01},
                       "inside_shape": {"cube": 0.3, "cylinder": 0.7},
                       "size": {"1": 0.6, "2": 0.4}})


def test_a_detection_goes_back_to_the_seen_object_it_was():
    from pbd_sim.nodes.perception_node import detection_msg, seen_object

    seen = seen_block()
    back = seen_object(detection_msg(seen, "block-3"))
    assert (back.kind, back.bbox, back.position) == (seen.kind, seen.bbox, seen.position)
    assert back.hypotheses.keys() == seen.hypotheses.keys()
    for attribute, scores in seen.hypotheses.items():
        assert back.hypotheses[attribute] == pytest.approx(scores)   # float32 on the wire


@pytest.mark.parametrize("change,words", [
    (lambda d: setattr(d, "kind", "table"), "has kind 'table'"),
    (lambda d: setattr(d.position, "x", float("nan")), "not finite"),
    (lambda d: d.attributes.pop(), "does not score both values of size"),
    (lambda d: setattr(d.attributes[0].results[0], "score", 1.5), "is not in [0, 1]"),
    (lambda d: setattr(d.attributes[1].results[0], "class_id", "blue"),
     "does not score both values of bounding_color"),
])
def test_a_detection_that_is_no_reading_is_refused_with_the_reason(change, words):
    from pbd_sim.nodes.perception_node import detection_msg, seen_object

    det = detection_msg(seen_block(), "block-3")
    change(det)
    with pytest.raises(ValueError) as err:
        seen_object(det)
    assert words in str(err.value)
