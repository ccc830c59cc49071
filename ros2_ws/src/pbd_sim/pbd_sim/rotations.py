"""
Rotations as NumPy arrays: rotation vectors and unit quaternions, without scipy.

The camera's mount (:mod:`pbd_sim.camera`, :mod:`pbd_sim.nodes.camera_msgs`) needs these
three conversions at every node's start; scipy's ``Rotation`` does the same, but importing
it costs a node 0.4-0.5 s of CPU at start, more than the rest of the world's start-up.
tests/pbd_sim/test_rotations.py checks them against scipy.

Quaternions are in ROS's order ``(x, y, z, w)`` (``geometry_msgs/Quaternion``), as scipy's.
"""
from __future__ import annotations

import numpy as np


def rotation_from_vector(rotvec) -> np.ndarray:
    """
    Return the rotation matrix of a rotation vector (axis times angle in radians).

    Rodrigues: ``R = I + sin(a) K + (1 - cos(a)) K^2`` with ``a = |r|`` and ``K`` the cross-product
    matrix of the unit axis ``r / a``.
    """
    r = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(r))
    if angle < 1e-15:
        return np.eye(3)
    k = r / angle
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def quaternion_from_rotation(rotation) -> np.ndarray:
    """
    Return the unit quaternion ``(x, y, z, w)`` of a 3 x 3 rotation matrix.

    Shepperd's method, as scipy's ``Rotation.from_matrix``: of ``4 w^2 - 1 = trace`` and
    ``4 x^2 - 1 = 2 R_00 - trace`` (and y, z alike) it solves for the largest component
    first, from the diagonal, and the others from the off-diagonal sums and differences
    divided by it: no division by a small number. That component comes out positive.
    """
    m = np.asarray(rotation, dtype=float)
    if m.shape != (3, 3):
        raise ValueError(f"a rotation matrix is 3 x 3, not {m.shape}")
    d = np.array([m[0, 0], m[1, 1], m[2, 2], np.trace(m)])
    k = int(np.argmax(d))
    q = np.empty(4)
    if k == 3:
        q[3] = 1.0 + d[3]
        q[0] = m[2, 1] - m[1, 2]
        q[1] = m[0, 2] - m[2, 0]
        q[2] = m[1, 0] - m[0, 1]
    else:
        i, j, n = k, (k + 1) % 3, (k + 2) % 3
        q[i] = 1.0 - d[3] + 2.0 * m[i, i]
        q[j] = m[j, i] + m[i, j]
        q[n] = m[n, i] + m[i, n]
        q[3] = m[n, j] - m[j, n]
    return q / np.linalg.norm(q)


def rotation_from_quaternion(quaternion) -> np.ndarray:
    """
    Return the rotation matrix of a quaternion ``(x, y, z, w)`` (normalized; not zero).

    ``R = I + 2 w [v]x + 2 [v]x^2`` for the unit quaternion ``(v, w)``, written out.
    """
    q = np.asarray(quaternion, dtype=float)
    norm = float(np.linalg.norm(q))
    if q.shape != (4,) or not np.isfinite(norm) or norm == 0.0:
        raise ValueError("a rotation's quaternion has four finite values, not all zero")
    x, y, z, w = q / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
