"""
The console's pictures: PNG and JPEG encoding, a bounded store, a rate gate, pixel mapping.

The world publishes a top-view picture after every reset and every placement, stamped
exactly like the scene or placement message it shows; :class:`ImageStore` keeps the
newest pictures by that stamp, so an execution's "before" picture is the one stamped like
its scene and its "after" picture the one stamped like its last placement.

:func:`top_view_pixels` maps world points to pixels of the ``"top"`` camera of
:mod:`pbd_sim.render`: ``p_clip = P V [x, y, z, 1]^T``, ``u = (1 + x_ndc) w / 2``,
``v = (1 - y_ndc) h / 2`` with pybullet's column-major view and projection matrices, so
the page can put a clickable spot over every block and place of the picture.

The camera's frames (what the robot sees) are JPEG (:func:`jpeg_bytes`, OpenCV): a
640x480 frame with the camera's noise took 0.8 ms and 34 KB as JPEG at quality 85,
against 125 ms and 513 KB as PNG (PIL, compress level 1; median of 10, this machine), and
it comes every placement and at ``camera_rate`` while a block moves. :class:`FrameGate`
takes at most ``rate`` of them a second; the newest one it passed over waits for its turn
(or for the detections that name it), so the frame after the last move is never lost.
"""
from __future__ import annotations

from collections import OrderedDict
import io
import math
import threading
import time
from typing import Callable

import numpy as np

_CONTENT_TYPES = {"png": "image/png", "jpg": "image/jpeg"}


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


def jpeg_bytes(rgb: np.ndarray, quality: int = 85) -> bytes:
    """Encode an (h, w, 3) uint8 RGB array as JPEG file bytes (OpenCV)."""
    import cv2

    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) RGB image, got shape {img.shape}")
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                            [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("OpenCV could not encode the frame as JPEG")
    return data.tobytes()


class FrameGate:
    """
    Let at most ``rate`` frames a second through; hold the newest one passed over.

    :meth:`offer` a frame: it is returned to take now when the last one taken is at least
    ``1 / rate`` s old, else held (replacing a frame held before, which is dropped).
    :meth:`due` returns the held frame once its turn has come, :meth:`release` at once
    when ``wanted(frame)`` (the detections name it). ``rate`` 0: every frame passes.
    Thread-safe; ``clock`` is for the tests.
    """

    def __init__(self, rate: float, clock: Callable[[], float] = time.monotonic):
        if rate < 0:
            raise ValueError("rate must be 0 (no limit) or positive")
        self.interval = 1.0 / rate if rate > 0 else 0.0
        self.clock = clock
        self._lock = threading.Lock()
        self._last = -math.inf
        self._held = None
        self.dropped = 0          # frames passed over and replaced before their turn

    def offer(self, frame):
        """Return ``frame`` to take now, or None (held for later)."""
        with self._lock:
            now = self.clock()
            if now - self._last >= self.interval:
                self._last, self._held = now, None
                return frame
            self.dropped += self._held is not None
            self._held = frame
            return None

    def due(self):
        """Return the held frame when its turn has come (None: none, or not yet)."""
        with self._lock:
            now = self.clock()
            if self._held is None or now - self._last < self.interval:
                return None
            frame, self._held, self._last = self._held, None, now
            return frame

    def release(self, wanted: Callable[[object], bool]):
        """Return the held frame now if ``wanted(frame)``, whatever the rate (else None)."""
        with self._lock:
            if self._held is None or not wanted(self._held):
                return None
            frame, self._held, self._last = self._held, None, self.clock()
            return frame


class ImageStore:
    """The newest ``capacity`` pictures by key (the stamp in nanoseconds, as text)."""

    def __init__(self, capacity: int = 200, suffix: str = "png"):
        if capacity < 1:
            raise ValueError("capacity must be at least 1")
        if suffix not in _CONTENT_TYPES:
            raise ValueError(f"suffix must be one of {sorted(_CONTENT_TYPES)}")
        self.capacity = capacity
        self.suffix, self.content_type = suffix, _CONTENT_TYPES[suffix]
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
