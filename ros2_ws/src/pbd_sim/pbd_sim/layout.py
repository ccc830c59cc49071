"""
Where things are on the table: block homes, place centers, drop slots, footprints.

Pure geometry (numpy only), shared by the world, the renderer and the tests. The world
frame has the robot base at the origin, x pointing away from the robot and z up; the
table top is ``z = 0``. Seen from above with x up (the pictures), blocks wait in a
column on the left (``y > 0``) and the places form a 2 x 2 grid on the right (``y < 0``),
as in Fig. 3 of the seed paper. Every home and slot lies within 0.71 m of the base, inside
the Panda's reach for a top-down grasp at table height (about 0.76 m).

Sizes
-----
A block of size "1" is 26 mm across (cube edge or cylinder diameter, equal height), size
"2" is 36 mm. A place of size "1" has half extents 90 x 65 mm (rectangle, or the
semi-axes of the ellipse), size "2" is 20 % larger. Each place has five fixed drop slots on
a ring (semi-axes 60 x 40 mm) around its center, which leaves the inner decal visible and
keeps blocks at least 8 mm apart, so blocks never stack or topple; the slot centers lie
inside even the smallest elliptical place.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BLOCK_EDGE = {"1": 0.026, "2": 0.036}                 # m, cube edge = cylinder diameter = height
PLACE_HALF_EXTENTS = {"1": (0.090, 0.065), "2": (0.108, 0.078)}   # m, along x and y
PLACE_THICKNESS = 0.004                               # m, the place is a flat plate on the table
SLOT_RING = (0.060, 0.040)                            # m, semi-axes of the ring of slots
N_SLOTS = 5


def slot_offsets(n_slots: int = N_SLOTS, ring: tuple[float, float] = SLOT_RING) -> np.ndarray:
    """
    Slot centers relative to the place center, shape (n_slots, 2).

    Slot k sits at angle ``pi/2 + 2 pi k / n`` on the ellipse with semi-axes ``ring``:
    slot 0 is on the +y side (towards the blocks), the others follow counter-clockwise
    seen from above.
    """
    angles = np.pi / 2 + 2 * np.pi * np.arange(n_slots) / n_slots
    return np.stack([ring[0] * np.cos(angles), ring[1] * np.sin(angles)], axis=1)


def inside_footprint(dx: float, dy: float, shape: str, half_extents: tuple[float, float]
                     ) -> bool:
    """
    Whether the point (dx, dy), relative to a place's center, lies on the place.

    rectangle: ``|dx| <= a and |dy| <= b``; ellipse: ``(dx/a)^2 + (dy/b)^2 <= 1``.
    """
    a, b = half_extents
    if shape == "rectangle":
        return abs(dx) <= a and abs(dy) <= b
    if shape == "ellipse":
        return (dx / a) ** 2 + (dy / b) ** 2 <= 1.0
    raise ValueError(f"unknown place shape {shape!r}")


@dataclass(frozen=True)
class Layout:
    """
    Table positions (x, y) in metres: block homes in scene order, place centers in scene order.

    The default is the reachable layout described in the module docstring; tests pass
    layouts with a place out of reach, fewer slots or slots off the places to provoke
    failed moves.
    """

    block_homes: tuple[tuple[float, float], ...] = (
        (0.62, 0.17), (0.54, 0.17), (0.46, 0.17), (0.38, 0.17), (0.30, 0.17))
    place_centers: tuple[tuple[float, float], ...] = (
        (0.57, -0.12), (0.57, -0.29), (0.34, -0.12), (0.34, -0.29))
    n_slots: int = N_SLOTS
    slot_ring: tuple[float, float] = SLOT_RING

    def slots(self, place_index: int) -> np.ndarray:
        """World (x, y) of the slots of the place at ``place_index``, shape (n_slots, 2)."""
        return (np.asarray(self.place_centers[place_index])
                + slot_offsets(self.n_slots, self.slot_ring))
