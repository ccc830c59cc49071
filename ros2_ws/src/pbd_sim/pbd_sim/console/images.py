"""
The world's pictures for the console: PNG encoding, a bounded store, table-to-pixel mapping.

The world publishes a top-view picture after every reset and every placement, stamped
exactly like the scene or placement message it shows; :class:`ImageStore` keeps the
newest pictures by that stamp, so an execution's "before" picture is the one stamped like
its scene and its "after" picture the one stamped like its last placement.

:func:`top_view_pixels` maps world points to pixels of the ``"top"`` camera of
:mod:`pbd_sim.render`: ``p_clip = P V [x, y, z, 1]^T``, ``u = (1 + x_ndc) w / 2``,
``v = (1 - y_ndc) h / 2`` with pybullet's column-major view and projection matrices, so
the page can put a clickable spot over every block and place of the picture.
"""
from __future__ import annotations

from collections import OrderedDict
import io
import threading

import numpy as np


def png_bytes(rgb: np.ndarray) -> bytes:
    """Encode an (h, w, 3) uint8 RGB array as PNG file bytes."""
    from PIL import Image

    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) RGB image, got shape {img.shape}")
    out = io.BytesIO()
    # compress_level 1: the pictures are flat-coloured, so fast compression is nearly as small
    Image.fromarray(img, "RGB").save(out, "PNG", compress_level=1)
    return out.getvalue()


class ImageStore:
    """The newest ``capacity`` PNG pictures by key (the stamp in nanoseconds, as text)."""

    def __init__(self, capacity: int = 200):
        if capacity < 1:
            raise ValueError("capacity must be at least 1")
        self.capacity = capacity
        self._images: OrderedDict[str, tuple[bytes, int, int]] = OrderedDict()
        self._lock = threading.Lock()
        self.latest: str | None = None   # key of the picture with the newest stamp

    def add(self, key: str, png: bytes, width: int, height: int) -> None:
        with self._lock:
            self._images[key] = (png, width, height)
            self._images.move_to_end(key)
            while len(self._images) > self.capacity:
                self._images.popitem(last=False)
            if (self.latest is None or self.latest not in self._images
                    or int(key) >= int(self.latest)):
                self.latest = key

    def get(self, key: str) -> bytes | None:
        with self._lock:
            item = self._images.get(key)
            return None if item is None else item[0]

    def __contains__(self, key) -> bool:
        with self._lock:
            return key in self._images

    def size(self, key: str) -> tuple[int, int] | None:
        with self._lock:
            item = self._images.get(key)
            return None if item is None else (item[1], item[2])


def top_view_pixels(points: np.ndarray, width: int, height: int, view: str = "top") -> np.ndarray:
    """Pixel (u, v) of each world point (n, 3) in a ``width`` x ``height`` render of ``view``."""
    import pybullet as p

    from ..render import VIEWS

    cam = VIEWS[view]
    view_m = np.array(p.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=cam.target, distance=cam.distance, yaw=cam.yaw, pitch=cam.pitch,
        roll=0.0, upAxisIndex=2)).reshape(4, 4).T          # column-major -> row-major
    proj_m = np.array(p.computeProjectionMatrixFOV(
        fov=cam.fov, aspect=width / height, nearVal=0.05, farVal=5.0)).reshape(4, 4).T
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    homogeneous = np.hstack([pts, np.ones((len(pts), 1))])
    clip = homogeneous @ (proj_m @ view_m).T
    ndc = clip[:, :3] / clip[:, 3:4]
    return np.column_stack([(1 + ndc[:, 0]) * width / 2, (1 - ndc[:, 1]) * height / 2])
