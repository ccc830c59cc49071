"""
pybullet bodies that show every attribute of Table I.

A block or place is one multibody: the base carries the collision shape and the *body*
in the background color; thin visual-only layers on its top face show the rest:

    layer                  shape              size (fraction of the top face)   color
    rim                    outside shape      1.00                              bounding color
    separator line         outside shape      0.80                              near-black
    inner face             outside shape      0.74                              background color
    decal                  inside shape       0.36 (blocks) / 0.27 x 0.22 (places) white

The separator line keeps the rim visible when the bounding and background colors are equal.
Outside shapes: cube (box) or cylinder for blocks, rectangle (box) or ellipse for places
(round shapes are drawn as elliptic prism meshes with flat caps); inside shapes use the same
primitives (cube/rectangle -> square/rectangle, cylinder/ellipse -> disc/ellipse). Size scales
the body (see :mod:`pbd_sim.layout`).
The redundant features f1..f10 have no look; they stay on the scene object only.

Every function takes a ``pybullet_utils.bullet_client.BulletClient`` so several worlds can
live in one process.
"""
from __future__ import annotations

import numpy as np

from .layout import BLOCK_EDGE, PLACE_HALF_EXTENTS, PLACE_THICKNESS
from .matching_task import SceneObject

COLORS = {"red": (0.85, 0.10, 0.10, 1.0), "green": (0.10, 0.62, 0.18, 1.0)}
SEPARATOR = (0.08, 0.08, 0.08, 1.0)
DECAL = (0.97, 0.97, 0.97, 1.0)
TABLE = (0.78, 0.76, 0.72, 1.0)
BLOCK_MASS = 0.05      # kg
LAYER = 0.0008         # m, thickness of one visual layer (stacked to avoid z-fighting)

# (scale of the top face, color key) from the bottom layer up; see the module docstring.
_LAYERS = (("rim", 1.00), ("separator", 0.80), ("inner", 0.74))
_ROUND = {"cylinder", "ellipse"}


def _ellipse_prism(a: float, b: float, height: float, n: int = 48):
    """
    Mesh of an elliptic prism centered at the origin: vertices, indices, normals.

    Caps and side have their own vertices so the caps get the flat normal (0, 0, +-1);
    shared vertices would shade a flat disc like a dome.
    """
    t = 2 * np.pi * np.arange(n) / n
    x, y = a * np.cos(t), b * np.sin(t)
    # outward normal of the ellipse at angle t is proportional to (cos t / a, sin t / b)
    nx, ny = np.cos(t) / a, np.sin(t) / b
    norm = np.hypot(nx, ny)
    nx, ny = nx / norm, ny / norm
    h = height / 2
    verts, normals, idx = [], [], []
    for z, nz in ((h, 1.0), (-h, -1.0)):                    # caps: center + ring
        base = len(verts)
        verts.append([0.0, 0.0, z])
        verts += [[x[i], y[i], z] for i in range(n)]
        normals += [[0.0, 0.0, nz]] * (n + 1)
        for i in range(n):
            j = (i + 1) % n
            # counter-clockwise seen from outside
            idx += [base, base + 1 + i, base + 1 + j] if nz > 0 else \
                   [base, base + 1 + j, base + 1 + i]
    base = len(verts)                                      # side: top ring, bottom ring
    verts += [[x[i], y[i], h] for i in range(n)] + [[x[i], y[i], -h] for i in range(n)]
    normals += [[nx[i], ny[i], 0.0] for i in range(n)] * 2
    for i in range(n):
        j = (i + 1) % n
        ti, tj, bi, bj = base + i, base + j, base + n + i, base + n + j
        idx += [ti, bi, bj, ti, bj, tj]
    return verts, idx, normals


def _visual(bc, shape: str, half: tuple[float, float], height: float, rgba):
    """Visual shape of a piece: a box for cube/rectangle, an elliptic prism mesh otherwise."""
    a, b = half
    if shape not in _ROUND:
        return bc.createVisualShape(bc.GEOM_BOX, halfExtents=[a, b, height / 2], rgbaColor=rgba)
    verts, idx, normals = _ellipse_prism(a, b, height)
    return bc.createVisualShape(bc.GEOM_MESH, vertices=verts, indices=idx, normals=normals,
                                rgbaColor=rgba)


def _collision(bc, shape: str, half: tuple[float, float], height: float):
    a, b = half
    if shape in _ROUND and abs(a - b) < 1e-12:
        return bc.createCollisionShape(bc.GEOM_CYLINDER, radius=a, height=height)
    # Places are flat plates; their collision is the bounding box (slots lie well inside).
    return bc.createCollisionShape(bc.GEOM_BOX, halfExtents=[a, b, height / 2])


def _decorated_body(bc, obj: SceneObject, half, height, mass, decal_half, position):
    attrs = obj.attributes
    outside, inside = attrs["outside_shape"], attrs["inside_shape"]
    colors = {"rim": COLORS[attrs["bounding_color"]], "separator": SEPARATOR,
              "inner": COLORS[attrs["background_color"]]}
    visuals, offsets = [], []
    for k, (name, scale) in enumerate(_LAYERS):
        visuals.append(_visual(bc, outside, (half[0] * scale, half[1] * scale), LAYER,
                               colors[name]))
        offsets.append([0, 0, height / 2 + LAYER * (k + 0.5)])
    visuals.append(_visual(bc, inside, decal_half, LAYER, DECAL))
    offsets.append([0, 0, height / 2 + LAYER * (len(_LAYERS) + 0.5)])
    n = len(visuals)
    return bc.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=_collision(bc, outside, half, height),
        baseVisualShapeIndex=_visual(bc, outside, half, height, colors["inner"]),
        basePosition=position,
        linkMasses=[0.0] * n, linkCollisionShapeIndices=[-1] * n,
        linkVisualShapeIndices=visuals, linkPositions=offsets,
        linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
        linkJointTypes=[bc.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)


def block_height(obj: SceneObject) -> float:
    return BLOCK_EDGE[obj.attributes["size"]]


def create_block(bc, obj: SceneObject, xy) -> int:
    """Create a dynamic block resting on the table at ``xy``; return its body id."""
    edge = block_height(obj)
    half = (edge / 2, edge / 2)
    return _decorated_body(bc, obj, half, edge, BLOCK_MASS, (0.18 * edge, 0.18 * edge),
                           [xy[0], xy[1], edge / 2])


def create_place(bc, obj: SceneObject, xy) -> int:
    """Create a static place plate on the table at ``xy``; return its body id."""
    half = PLACE_HALF_EXTENTS[obj.attributes["size"]]
    return _decorated_body(bc, obj, half, PLACE_THICKNESS, 0.0,
                           (0.27 * half[0], 0.22 * half[1]),
                           [xy[0], xy[1], PLACE_THICKNESS / 2])


def create_table(bc, half_extents=(1.0, 1.0)) -> int:
    """Create a static table top whose upper face is ``z = 0``."""
    h = 0.02
    col = bc.createCollisionShape(bc.GEOM_BOX, halfExtents=[half_extents[0], half_extents[1], h])
    vis = bc.createVisualShape(bc.GEOM_BOX, halfExtents=[half_extents[0], half_extents[1], h],
                               rgbaColor=TABLE)
    return bc.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                              baseVisualShapeIndex=vis, basePosition=[0.3, 0.0, -h])
