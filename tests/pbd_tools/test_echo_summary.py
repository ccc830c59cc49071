"""
pbd echo prints a large binary message as one summary line, anything else as YAML.

Formatting only (the command's own function); tests/graph/test_camera_graph.py echoes the
world's camera over DDS.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header

from pbd_tools.commands.echo import DEFAULT_TRUNCATE_LENGTH, formatted, LARGE_DATA

SHOWN = {"truncate_length": DEFAULT_TRUNCATE_LENGTH, "no_arr": False, "no_str": False}
HEADER = Header(stamp=Time(sec=12, nanosec=5), frame_id="pbd_camera_optical")


def test_an_image_is_one_line_with_size_encoding_bytes_and_stamp():
    img = Image(header=HEADER, width=640, height=480, encoding="rgb8", step=1920,
                data=bytes(640 * 480 * 3))
    assert formatted(img, [], SHOWN) == (
        "sensor_msgs/msg/Image 640x480 rgb8, 921600 bytes, stamp 12.000000005, "
        "frame pbd_camera_optical\n")


def test_a_compressed_image_says_its_format():
    jpeg = CompressedImage(header=HEADER, format="jpeg", data=bytes(LARGE_DATA + 1))
    assert formatted(jpeg, [], SHOWN).startswith(
        f"sensor_msgs/msg/CompressedImage jpeg, {LARGE_DATA + 1} bytes, stamp 12.000000005")


def test_a_small_image_full_length_or_a_field_prints_yaml_as_before():
    small = Image(header=HEADER, width=2, height=1, encoding="rgb8", step=6, data=bytes(6))
    assert formatted(small, [], SHOWN).startswith("header:\n")
    big = Image(header=HEADER, width=64, height=64, encoding="mono8", step=64,
                data=bytes(64 * 64 + 64))
    whole = formatted(big, [], dict(SHOWN, truncate_length=None))
    assert whole.startswith("header:\n") and "encoding: mono8" in whole
    assert len(whole) > 2 * (64 * 64 + 64)     # every byte printed
