"""
A camera's calibration as perception receives it: intrinsics, image size, pose on the table.

Only what a ``sensor_msgs/CameraInfo`` and the camera's mount pose carry; checked on the
way in, so a bad calibration is refused with one short reason and never reaches the math.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_SIDE = 8192          # pixels: a larger image is refused
_ROTATION_TOLERANCE = 1e-4


def _matrix(values, shape, name) -> np.ndarray:
    try:
        m = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers") from None
    if m.size != shape[0] * shape[1]:
        raise ValueError(f"{name} must have {shape[0] * shape[1]} numbers, not {m.size}")
    m = m.reshape(shape)
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} has a value that is not finite")
    m.setflags(write=False)
    return m


@dataclass(frozen=True, eq=False)
class Calibration:
    """
    A camera's calibration, checked when made.

    ``k`` (3 x 3 camera matrix), image ``width`` and ``height``, and ``table_from_camera``
    (4 x 4: the optical frame's pose in the table frame, table top ``z = 0``).

    Built by :meth:`from_camera_info` (or directly); either way it is checked: positive
    focal lengths, a camera matrix of the form [fx s cx; 0 fy cy; 0 0 1], sizes from 1 to
    :data:`MAX_SIDE`, a rigid pose, every number finite. A bad one raises ValueError.
    """

    k: np.ndarray
    width: int
    height: int
    table_from_camera: np.ndarray

    def __post_init__(self):
        k = _matrix(self.k, (3, 3), "the camera matrix K")
        if k[0, 0] <= 0 or k[1, 1] <= 0:
            raise ValueError(f"the focal lengths must be positive, not fx={k[0, 0]:.4g}, "
                             f"fy={k[1, 1]:.4g}")
        if k[1, 0] != 0 or k[2, 0] != 0 or k[2, 1] != 0 or k[2, 2] != 1:
            raise ValueError("the camera matrix K must read [fx s cx; 0 fy cy; 0 0 1]")
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"the image {name} must be an integer")
            if not 1 <= value <= MAX_SIDE:
                raise ValueError(f"the image {name} must be 1 to {MAX_SIDE} pixels, "
                                 f"not {int(value)}")
            object.__setattr__(self, name, int(value))
        pose = _matrix(self.table_from_camera, (4, 4), "the camera pose table_from_camera")
        r = pose[:3, :3]
        if (np.abs(pose[3] - (0, 0, 0, 1)).max() > 0
                or np.abs(r.T @ r - np.eye(3)).max() > _ROTATION_TOLERANCE
                or abs(np.linalg.det(r) - 1) > _ROTATION_TOLERANCE):
            raise ValueError("the camera pose table_from_camera must be a rigid transform "
                             "(a rotation and a translation)")
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "table_from_camera", pose)

    @classmethod
    def from_camera_info(cls, k, width, height, table_from_camera) -> "Calibration":
        """Make one of a CameraInfo's ``k`` (9 numbers, row-major), width, height and the pose."""
        return cls(k, width, height, table_from_camera)

    def key(self) -> bytes:
        """Bytes that equal for equal calibrations (to cache what depends on one)."""
        return (self.k.tobytes() + self.table_from_camera.tobytes()
                + np.array([self.width, self.height]).tobytes())

    def rays(self, u, v) -> np.ndarray:
        """Table-frame directions (..., 3) of the rays through pixels (u, v), unit optical z."""
        k_inv = np.linalg.inv(self.k)
        pix = np.stack([np.asarray(u, dtype=float), np.asarray(v, dtype=float),
                        np.ones(np.shape(u))], axis=-1)
        return (pix @ k_inv.T) @ self.table_from_camera[:3, :3].T

    def on_plane(self, u, v, z) -> np.ndarray:
        """Table points (..., 3) where the rays through (u, v) meet the plane at height z."""
        rays = self.rays(u, v)
        origin = self.table_from_camera[:3, 3]
        s = np.asarray((np.asarray(z, dtype=float) - origin[2]) / rays[..., 2])
        return origin + s[..., None] * rays
