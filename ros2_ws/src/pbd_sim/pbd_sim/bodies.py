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
the body, and the decal's fraction is the geometry's (see :class:`pbd_sim.layout.Geometry`:
the ``hard`` camera preset builds smaller decals and nearer sizes).
:func:`paint` gives one body its colors, each shaded by a small offset (the camera
presets of :mod:`pbd_sim.camera`: no two objects share an exact RGB).
The redundant features f1..f10 have no look; they stay on the scene object only.

Every function takes a ``pybullet_utils.bullet_client.BulletClient`` so several worlds can
live in one process.

Nothing is made twice: pybullet never gives back the memory of a shape, and little of a
removed multibody's (creating the bodies anew for every scene load grew a world by about
1.5 MB a load). So each distinct visual and collision shape (kind, size, color) is created
once per client and shared, and a :class:`BodyPool` keeps the bodies of earlier scenes
instead of removing them: a body of the same look (kind, shapes, colors, size) is moved
into the next scene, the rest wait on a parking shelf far off the table (out of the
cameras' and the arm's reach, each on its own spot, so they never touch).

A parked body sleeps, and nothing wakes it. pybullet makes bodies that never sleep, and an
awake body resting on the shelf costs the physics a contact on every step: a placement by
hand took 15 ms with 12 bodies in the world and 50 ms with 75
(results/speed/world-placements.md). A body merely put to sleep is woken by its own first
step's settling and stays awake for the 2 s it takes to fall asleep again, so the pool
also forbids it to wake. It is also taken out of collision detection (collision group and
mask 0): asleep, the parked bodies still cost every step their broadphase pairs, about a
fifth of a step with 70 of them. Brought back to the table, a body is made as pybullet
creates it: awake, able to wake, never to sleep, in pybullet's own collision group and
mask for its kind (dynamic blocks: group 1, mask all; static places: group 2, mask all
but static).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
import tempfile
import weakref

import numpy as np

from .layout import Geometry, NOMINAL, PLACE_THICKNESS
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
# pybullet's collision (group, mask) for a new body: btBroadphaseProxy's DefaultFilter and
# AllFilter for a dynamic one, StaticFilter and AllFilter ^ StaticFilter for a static one.
COLLIDES = {"block": (1, -1), "place": (2, -1 ^ 2)}
PARKED = (0, 0)   # a parked body collides with nothing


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


# client -> {(what, shape, half, height, rgba): shape index}; see the module docstring.
_SHAPES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _shared(make):
    """Make ``make(bc, *key)`` create its shape once per client and key, then reuse it."""
    def shared(bc, *key):
        cache = _SHAPES.setdefault(bc, {})
        full_key = (make.__name__,) + tuple(tuple(k) if isinstance(k, list) else k
                                            for k in key)
        if full_key not in cache:
            cache[full_key] = make(bc, *key)
        return cache[full_key]
    shared.__doc__ = make.__doc__
    return shared


def prism_file(a: float, b: float, height: float) -> str:
    """
    Path of an OBJ file of the elliptic prism of semi-axes (a, b) and ``height`` (written once).

    Round pieces are drawn from such files: the EGL renderer (:mod:`pbd_sim.camera`) draws
    meshes from files but not meshes given as vertex lists, and it keeps one mesh per
    file name whatever its scale, so each size has a file of its own.
    """
    verts, idx, normals = _ellipse_prism(a, b, height)
    text = "".join(f"v {x:.7f} {y:.7f} {z:.7f}\n" for x, y, z in verts)
    text += "".join(f"vn {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in normals)
    text += "".join(f"f {idx[i] + 1}//{idx[i] + 1} {idx[i + 1] + 1}//{idx[i + 1] + 1} "
                    f"{idx[i + 2] + 1}//{idx[i + 2] + 1}\n" for i in range(0, len(idx), 3))
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / f"pbd_sim_prism_{digest}.obj"
    if not path.exists():
        scratch = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        scratch.write_text(text)
        os.replace(scratch, path)      # atomic: a reader never sees half a file
    return str(path)


@_shared
def _visual(bc, shape: str, half: tuple[float, float], height: float, rgba):
    """Visual shape of a piece: a box for cube/rectangle, a scaled round prism otherwise."""
    a, b = half
    if shape not in _ROUND:
        return bc.createVisualShape(bc.GEOM_BOX, halfExtents=[a, b, height / 2], rgbaColor=rgba)
    return bc.createVisualShape(bc.GEOM_MESH, fileName=prism_file(a, b, height), rgbaColor=rgba)


@_shared
def _collision(bc, shape: str, half: tuple[float, float], height: float):
    a, b = half
    if shape in _ROUND and abs(a - b) < 1e-12:
        return bc.createCollisionShape(bc.GEOM_CYLINDER, radius=a, height=height)
    # Places are flat plates; their collision is the bounding box (slots lie well inside).
    return bc.createCollisionShape(bc.GEOM_BOX, halfExtents=[a, b, height / 2])


def layer_colors(obj: SceneObject, shade=(0.0, 0.0, 0.0)) -> dict[str, tuple]:
    """
    RGBA of each part of ``obj``'s body, every channel shifted by ``shade`` (clipped to [0, 1]).

    Parts: ``body`` (the base, sides), ``rim``, ``separator``, ``inner`` and ``decal``.
    """
    attrs = obj.attributes

    def shaded(rgba):
        return tuple(float(np.clip(c + d, 0.0, 1.0)) for c, d in zip(rgba[:3], shade)) + (1.0,)

    background = COLORS[attrs["background_color"]]
    return {"body": shaded(background), "rim": shaded(COLORS[attrs["bounding_color"]]),
            "separator": shaded(SEPARATOR), "inner": shaded(background),
            "decal": shaded(DECAL)}


# the parts of a body in link order: -1 is the base, then the layers and the decal
PARTS = ("body",) + tuple(name for name, _ in _LAYERS) + ("decal",)


def paint(bc, body: int, obj: SceneObject, shade=(0.0, 0.0, 0.0)) -> None:
    """Color ``body`` (made for ``obj``) with :func:`layer_colors` of ``shade``."""
    colors = layer_colors(obj, shade)
    for link, part in enumerate(PARTS, start=-1):
        bc.changeVisualShape(body, link, rgbaColor=colors[part])


def _decorated_body(bc, obj: SceneObject, half, height, mass, decal_half, position):
    attrs = obj.attributes
    outside, inside = attrs["outside_shape"], attrs["inside_shape"]
    colors = layer_colors(obj)
    visuals, offsets = [], []
    for k, (name, scale) in enumerate(_LAYERS):
        visuals.append(_visual(bc, outside, (half[0] * scale, half[1] * scale), LAYER,
                               colors[name]))
        offsets.append([0, 0, height / 2 + LAYER * (k + 0.5)])
    visuals.append(_visual(bc, inside, decal_half, LAYER, colors["decal"]))
    offsets.append([0, 0, height / 2 + LAYER * (len(_LAYERS) + 0.5)])
    n = len(visuals)
    return bc.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=_collision(bc, outside, half, height),
        baseVisualShapeIndex=_visual(bc, outside, half, height, colors["body"]),
        basePosition=position,
        linkMasses=[0.0] * n, linkCollisionShapeIndices=[-1] * n,
        linkVisualShapeIndices=visuals, linkPositions=offsets,
        linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
        linkJointTypes=[bc.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)


def block_height(obj: SceneObject, geometry: Geometry = NOMINAL) -> float:
    return geometry.edge(obj.attributes["size"])


def rest_height(obj: SceneObject, geometry: Geometry = NOMINAL) -> float:
    """Height of ``obj``'s center above the table when it rests there."""
    return (PLACE_THICKNESS if obj.kind == "place" else block_height(obj, geometry)) / 2


def top_height(obj: SceneObject, geometry: Geometry = NOMINAL) -> float:
    """Height above the table of the visible top (the decal) of ``obj`` resting there."""
    return 2 * rest_height(obj, geometry) + LAYER * (len(_LAYERS) + 1)


def create_block(bc, obj: SceneObject, xy, geometry: Geometry = NOMINAL) -> int:
    """Create a dynamic block resting on the table at ``xy``; return its body id."""
    edge = block_height(obj, geometry)
    half = (edge / 2, edge / 2)
    decal = geometry.block_decal * edge
    return _decorated_body(bc, obj, half, edge, BLOCK_MASS, (decal, decal),
                           [xy[0], xy[1], edge / 2])


def create_place(bc, obj: SceneObject, xy, geometry: Geometry = NOMINAL) -> int:
    """Create a static place plate on the table at ``xy``; return its body id."""
    half = geometry.half_extents(obj.attributes["size"])
    return _decorated_body(bc, obj, half, PLACE_THICKNESS, 0.0,
                           (geometry.place_decal[0] * half[0], geometry.place_decal[1] * half[1]),
                           [xy[0], xy[1], PLACE_THICKNESS / 2])


def create_table(bc, half_extents=(1.0, 1.0), center=(0.3, 0.0)) -> int:
    """Create a static table top whose upper face is ``z = 0``."""
    h = 0.02
    col = bc.createCollisionShape(bc.GEOM_BOX, halfExtents=[half_extents[0], half_extents[1], h])
    vis = bc.createVisualShape(bc.GEOM_BOX, halfExtents=[half_extents[0], half_extents[1], h],
                               rgbaColor=TABLE)
    return bc.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                              baseVisualShapeIndex=vis, basePosition=[center[0], center[1], -h])


PARK_ORIGIN = (0.3, 30.0)   # m, corner of the parking shelf (far off the table)
PARK_PITCH = 0.3            # m, between two parked bodies (wider than any piece)
PARK_COLUMNS = 20           # spots in a row of the shelf; it has room for 100 rows


def look(obj: SceneObject, geometry: Geometry = NOMINAL) -> tuple:
    """Return what a body shows of ``obj`` (two objects of one look share a body)."""
    a = obj.attributes
    return (obj.kind, a["outside_shape"], a["inside_shape"], a["bounding_color"],
            a["background_color"], a["size"], geometry)


class BodyPool:
    """
    The bodies of one client's pieces, reused across scenes (module docstring).

    :meth:`park_all` sends every body to its spot on the shelf; :meth:`take` brings one
    of the object's look to ``xy`` on the table (at rest, upright), creating it only when
    every body of that look is already in use. ``on_create(body)`` is called once for
    each new body (the arm is told to ignore it).
    """

    def __init__(self, bc, on_create=lambda body: None):
        self.bc = bc
        self._on_create = on_create
        self._spot: dict[int, int] = {}          # body -> its parking spot number
        self._free: dict[tuple, list[int]] = {}  # look -> parked bodies of that look
        self._in_use: dict[int, tuple] = {}      # body on the table -> its look
        self._rest_z: dict[int, float] = {}      # body -> its center's height at rest
        create_table(bc, half_extents=(PARK_COLUMNS / 2 * PARK_PITCH, 50 * PARK_PITCH),
                     center=(PARK_ORIGIN[0] + (PARK_COLUMNS - 1) / 2 * PARK_PITCH,
                             PARK_ORIGIN[1] + 49.5 * PARK_PITCH))

    def park_all(self) -> None:
        """Move every body on the table to its parking spot, at rest and asleep."""
        for body, key in self._in_use.items():
            self._free.setdefault(key, []).append(body)
            self._put(body, self._parking(body))
            self._activation(body, "ENABLE_SLEEPING", "SLEEP", "DISABLE_WAKEUP")
            self.bc.setCollisionFilterGroupMask(body, -1, *PARKED)
        self._in_use = {}

    def take(self, obj: SceneObject, xy, geometry: Geometry = NOMINAL) -> int:
        """Return a body of ``obj``'s look (in ``geometry``) resting at ``xy`` on the table."""
        key = look(obj, geometry)
        free = self._free.get(key)
        if free:
            body = free.pop(0)
        else:
            body = (create_block if obj.kind == "block" else create_place)(self.bc, obj, xy,
                                                                           geometry)
            self._spot[body] = len(self._spot)
            self._rest_z[body] = rest_height(obj, geometry)
            self._on_create(body)
        self._in_use[body] = key
        self._put(body, (xy[0], xy[1], self._rest_z[body]))
        self._activation(body, "ENABLE_WAKEUP", "DISABLE_SLEEPING", "WAKE_UP")
        self.bc.setCollisionFilterGroupMask(body, -1, *COLLIDES[obj.kind])
        return body

    def _parking(self, body: int) -> tuple[float, float, float]:
        row, column = divmod(self._spot[body], PARK_COLUMNS)
        return (PARK_ORIGIN[0] + column * PARK_PITCH, PARK_ORIGIN[1] + row * PARK_PITCH,
                self._rest_z[body])

    def _put(self, body: int, position) -> None:
        """Set ``body`` at ``position``, upright and still."""
        self.bc.resetBasePositionAndOrientation(body, position, [0, 0, 0, 1])
        self.bc.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])

    def _activation(self, body: int, *states: str) -> None:
        """Apply pybullet's ``ACTIVATION_STATE_<state>`` s to ``body``, in this order."""
        for state in states:
            # One a call: "enable sleeping | sleep" in one call left bodies awake here.
            self.bc.changeDynamics(body, -1,
                                   activationState=getattr(self.bc, "ACTIVATION_STATE_" + state))
