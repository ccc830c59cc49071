"""
Between camera frames (NumPy arrays, a calibration) and ``sensor_msgs`` messages.

The one home of the camera's message layout, used by the world node (which publishes the
frames) and the perception node (which reads them back, refusing what does not fit):

- :func:`image_msg` / :func:`depth_msg`: ``rgb8`` and ``32FC1`` (metres) ``Image``;
- :func:`camera_info_msg`: ``CameraInfo`` from the fields of a calibration (K, P, R,
  ``plumb_bob`` with zero distortion);
- :func:`mount_msg` / :func:`mount_matrix`: the camera's pose in the table frame as a
  ``TransformStamped`` (parent "table", child the optical frame: what a full install
  would publish on ``/tf_static``) and back to a 4x4 matrix;
- :func:`image_array`: an ``Image`` back to an array, or ``ValueError`` saying why not
  (an unsupported encoding, step, width and height that disagree with the data length,
  an empty image, an image over ``pbd_tools.bounded.IMAGE_SIDE``). The refusal quotes
  at most :data:`pbd_tools.bounded.QUOTE_CHARS` characters of what it refuses.
"""
from __future__ import annotations

from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
import numpy as np
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from pbd_tools import graph
from pbd_tools.bounded import IMAGE_SIDE, quote

from ..rotations import quaternion_from_rotation, rotation_from_quaternion

RGB8, DEPTH32 = "rgb8", "32FC1"
#: encoding -> (channels, NumPy dtype of one channel, little endian)
ENCODINGS = {RGB8: (3, np.dtype("u1")), DEPTH32: (1, np.dtype("<f4"))}


def image_msg(rgb: np.ndarray, header: Header) -> Image:
    """Return an ``rgb8`` Image of an (h, w, 3) uint8 array."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape
    return Image(header=header, height=h, width=w, encoding=RGB8, is_bigendian=0,
                 step=3 * w, data=rgb.tobytes())


def depth_msg(depth: np.ndarray, header: Header) -> Image:
    """Return a ``32FC1`` Image (metres, little endian) of an (h, w) float array."""
    depth = np.ascontiguousarray(depth, dtype="<f4")
    h, w = depth.shape
    return Image(header=header, height=h, width=w, encoding=DEPTH32, is_bigendian=0,
                 step=4 * w, data=depth.tobytes())


def camera_info_msg(fields: dict, header: Header) -> CameraInfo:
    """
    Return a ``CameraInfo`` from a calibration's fields (``CameraModel.camera_info_fields``).

    ``fields``: ``width``, ``height``, ``k`` (9), ``p`` (12), ``d``, ``r`` (9),
    ``distortion_model``.
    """
    return CameraInfo(header=header, width=int(fields["width"]), height=int(fields["height"]),
                      distortion_model=str(fields["distortion_model"]),
                      d=[float(v) for v in fields["d"]],
                      k=[float(v) for v in np.ravel(fields["k"])],
                      r=[float(v) for v in np.ravel(fields["r"])],
                      p=[float(v) for v in np.ravel(fields["p"])])


def mount_msg(table_from_camera: np.ndarray, stamp, child_frame: str) -> TransformStamped:
    """Return the camera's pose (a 4x4 matrix, optical frame in the table frame) as a transform."""
    m = np.asarray(table_from_camera, dtype=float)
    x, y, z, w = quaternion_from_rotation(m[:3, :3])
    t = m[:3, 3]
    return TransformStamped(
        header=Header(stamp=stamp, frame_id=graph.TABLE_FRAME), child_frame_id=child_frame,
        transform=Transform(
            translation=Vector3(x=float(t[0]), y=float(t[1]), z=float(t[2])),
            rotation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w))))


def mount_matrix(msg: TransformStamped) -> np.ndarray:
    """Return the 4x4 matrix of a mount transform; ValueError for one that is not a pose."""
    q = msg.transform.rotation
    t = msg.transform.translation
    values = np.array([q.x, q.y, q.z, q.w, t.x, t.y, t.z], dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError("the camera mount has a value that is not finite")
    norm = float(np.linalg.norm(values[:4]))
    if abs(norm - 1.0) > 1e-3:
        raise ValueError(f"the camera mount's rotation is not a unit quaternion "
                         f"(norm {norm:.4g})")
    m = np.eye(4)
    m[:3, :3] = rotation_from_quaternion(values[:4])
    m[:3, 3] = values[4:]
    return m


def image_array(msg: Image, encoding: str) -> np.ndarray:
    """
    Return the pixels of ``msg``, which must be in ``encoding`` (:data:`ENCODINGS`).

    (h, w, 3) uint8 for ``rgb8``, (h, w) float32 for ``32FC1``; a copy, never a view of
    the message. ValueError, with the reason, for an image that is refused.
    """
    if msg.encoding != encoding:
        raise ValueError(f"an image in encoding {quote(msg.encoding)} is not supported "
                         f"here; send {encoding}")
    channels, dtype = ENCODINGS[encoding]
    h, w, step, n = int(msg.height), int(msg.width), int(msg.step), len(msg.data)
    if h == 0 or w == 0 or n == 0:
        raise ValueError(f"an empty image ({w}x{h}, {n} bytes of data)")
    if h > IMAGE_SIDE or w > IMAGE_SIDE:
        raise ValueError(f"an image of {w}x{h} is larger than {IMAGE_SIDE} pixels a side")
    row = w * channels * dtype.itemsize
    if step < row or n != step * h:
        raise ValueError(f"step, width and height disagree with the data: a {w}x{h} "
                         f"{encoding} image of step {step} has {step * h} bytes (a row "
                         f"needs {row}), and the data has {n}")
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(h, step)[:, :row]
    order = dtype.newbyteorder(">" if msg.is_bigendian else "<")
    pixels = np.ascontiguousarray(raw).view(order).astype(dtype.newbyteorder("="))
    return pixels.reshape(h, w, channels) if channels > 1 else pixels.reshape(h, w)
