"""
pbd_sim.rotations against scipy's ``Rotation`` (an independent reference).

Random rotations, and the ones where a naive formula divides by zero: the identity, half
turns about each axis (trace -1) and the camera's looking-down mount.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pbd_sim.camera import NOMINAL_CAMERA
from pbd_sim.rotations import (quaternion_from_rotation, rotation_from_quaternion,
                               rotation_from_vector)


def rotations() -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    special = [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
               np.diag([-1.0, -1.0, 1.0]), NOMINAL_CAMERA.pose()[:3, :3]]
    return special + list(Rotation.random(200, random_state=rng).as_matrix())


def test_the_quaternion_of_a_rotation_is_scipys():
    for m in rotations():
        q = quaternion_from_rotation(m)
        expected = Rotation.from_matrix(m).as_quat()
        # q and -q are one rotation; the same method gives the same sign
        assert np.allclose(q, expected, atol=1e-12) or np.allclose(q, -expected, atol=1e-12)
        assert np.isclose(np.linalg.norm(q), 1.0)


def test_the_rotation_of_a_quaternion_is_scipys_and_goes_back():
    rng = np.random.default_rng(8)
    for q in list(rng.normal(size=(200, 4))) + [np.array([0.0, 0.0, 0.0, 2.0])]:
        m = rotation_from_quaternion(q)             # not unit: normalized first
        assert np.allclose(m, Rotation.from_quat(q).as_matrix(), atol=1e-12)
        back = quaternion_from_rotation(m)
        assert np.isclose(abs(np.dot(back, q / np.linalg.norm(q))), 1.0)


def test_the_rotation_of_a_rotation_vector_is_scipys():
    rng = np.random.default_rng(9)
    for r in list(rng.normal(scale=1.5, size=(100, 3))) + [np.zeros(3), np.array([np.pi, 0, 0])]:
        assert np.allclose(rotation_from_vector(r), Rotation.from_rotvec(r).as_matrix(),
                           atol=1e-12)


@pytest.mark.parametrize("bad", [np.zeros(4), [1.0, 0.0, np.nan, 0.0], [1.0, 0.0, 0.0]])
def test_a_quaternion_that_is_no_rotation_is_refused(bad):
    with pytest.raises(ValueError, match="four finite values"):
        rotation_from_quaternion(bad)


def test_a_matrix_that_is_not_3_by_3_is_refused():
    with pytest.raises(ValueError, match="3 x 3"):
        quaternion_from_rotation(np.eye(4))
