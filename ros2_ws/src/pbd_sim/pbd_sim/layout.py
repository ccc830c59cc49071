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

These are the sizes of :data:`NOMINAL`, the geometry of the camera presets ``none`` and
``realistic`` (:mod:`pbd_sim.camera`). The ``hard`` preset builds its pieces with
:data:`NEAR_SIZES`: sizes nearer each other (blocks 29 and 33 mm, places 6 % apart) and
smaller inside-shape decals, so a camera misreads some of them. A :class:`Geometry` is the
one home of every size; the world, the bodies and the camera read it from here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIZES = ("1", "2")
PLACE_THICKNESS = 0.004                               # m, the place is a flat plate on the table
DROP_GAP = 0.003                                      # m, a block is released this far above it


@dataclass(frozen=True)
class Geometry:
    """
    The sizes of the pieces (metres), by size value "1" and "2" in :data:`SIZES` order.

    ``block_edges``: cube edge = cylinder diameter = height; ``place_half_extents``: along x
    and y (rectangle, or the semi-axes of the ellipse); ``block_decal``: half side (or
    radius) of a block's inside-shape decal over its edge; ``place_decal``: half extents of
    a place's decal over the place's half extents.
    """

    block_edges: tuple[float, float] = (0.026, 0.036)
    place_half_extents: tuple[tuple[float, float], tuple[float, float]] = (
        (0.090, 0.065), (0.108, 0.078))
    block_decal: float = 0.18
    place_decal: tuple[float, float] = (0.27, 0.22)

    def edge(self, size: str) -> float:
        """Edge (= height) of a block of ``size``."""
        return self.block_edges[SIZES.index(size)]

    def half_extents(self, size: str) -> tuple[float, float]:
        """Half extents (x, y) of a place of ``size``."""
        return self.place_half_extents[SIZES.index(size)]


NOMINAL = Geometry()
NEAR_SIZES = Geometry(block_edges=(0.029, 0.033),
                      place_half_extents=((0.095, 0.069), (0.101, 0.073)),
                      block_decal=0.11, place_decal=(0.16, 0.13))
BLOCK_EDGE = dict(zip(SIZES, NOMINAL.block_edges))          # m, of the nominal geometry
PLACE_HALF_EXTENTS = dict(zip(SIZES, NOMINAL.place_half_extents))   # m, along x and y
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
