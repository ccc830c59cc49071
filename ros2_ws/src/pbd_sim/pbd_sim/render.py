"""
Headless pictures of the tabletop: pybullet's ER_TINY_RENDERER (CPU, no display) to PNG.

Two fixed cameras: ``"top"`` looks straight down with the far side of the table (+x) at
the top of the image, so blocks appear on the left and places on the right as in Fig. 3 of
the seed paper; ``"angled"`` looks from across the table, facing the robot, 50 degrees
down (so blocks appear on the right), which shows the cube/cylinder bodies and the two
sizes in relief. PNG files are written with zlib only.

These are pictures for people (the README, the console), drawn by TinyRenderer with the
nominal look. The robot's own calibrated RGB-D camera, with its noise presets and the EGL
renderer, is :mod:`pbd_sim.camera`; both render through its one :func:`~pbd_sim.camera.capture`.
:func:`body_ids` gives, for a check of what a picture shows, the body behind every pixel
(the simulator's truth).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import struct
import zlib

import numpy as np

from .camera import capture


@dataclass(frozen=True)
class Camera:
    """A pybullet camera: target point, distance, yaw/pitch in degrees, vertical field of view."""

    target: tuple[float, float, float]
    distance: float
    yaw: float
    pitch: float
    fov: float = 40.0


VIEWS = {
    # yaw 90 and up axis z put world +x at the top of the image and +y on the left.
    "top": Camera(target=(0.46, -0.075, 0.0), distance=0.82, yaw=-90.0, pitch=-89.9, fov=40.0),
    "angled": Camera(target=(0.44, -0.05, 0.0), distance=0.8, yaw=90.0, pitch=-50.0, fov=45.0),
}


def _matrices(bc, view: str, width: int, height: int) -> tuple[list, list]:
    """Return the (view, projection) matrices of a named view at ``width`` x ``height``."""
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; choose one of {sorted(VIEWS)}")
    cam = VIEWS[view]
    viewm = bc.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=cam.target,
                                                 distance=cam.distance, yaw=cam.yaw,
                                                 pitch=cam.pitch, roll=0.0, upAxisIndex=2)
    proj = bc.computeProjectionMatrixFOV(fov=cam.fov, aspect=width / height, nearVal=0.05,
                                         farVal=5.0)
    return viewm, proj


def render(bc, view: str = "top", width: int = 800, height: int = 600) -> np.ndarray:
    """RGB image (height, width, 3) uint8 of the world in client ``bc`` from a named view."""
    return capture(bc, width, height, *_matrices(bc, view, width, height))[0]


def body_ids(bc, view: str = "top", width: int = 800, height: int = 600) -> np.ndarray:
    """
    Return the body each pixel of a named view shows, (height, width) int (-1: none).

    pybullet's segmentation buffer: the simulator's truth, for checks of what a picture
    shows (the tests), never for perception.
    """
    return capture(bc, width, height, *_matrices(bc, view, width, height),
                   segmentation=True)[2]


def write_png(image: np.ndarray, path) -> Path:
    """Write an RGB uint8 array (h, w, 3) as an 8-bit PNG; returns the path."""
    img = np.ascontiguousarray(image, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) RGB image, got shape {img.shape}")
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[i].tobytes() for i in range(h))  # filter type 0 per row

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    png = (b"\x89PNG\r\n\x1a\n"
           + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png)
    return path
