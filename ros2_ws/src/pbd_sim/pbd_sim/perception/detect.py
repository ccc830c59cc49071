"""
Every block and place in one RGB-D frame, read from its pixels and the calibration alone.

The steps (OpenCV 4.6 calls only, so Ubuntu 24.04's python3-opencv runs it):

1. Heights. Each pixel's depth and ray give its height over the table (table frame). The
   table covers most of the view, so a plane fitted to the heights near their median is
   the table as this camera sees it: subtracting it removes the camera's height and tilt
   errors (a calibration off by millimetres still reads heights right). Without depth, the
   rays meet the table plane and the objects are found by their color instead.
2. Blocks are what stands higher than :data:`TALL`; a block's top face is its part within
   a few noise widths of its highest level (the sides are lower). Places are what lies
   between :data:`FLAT` and :data:`TALL`, away from the blocks, with their convex hull as
   their outline (a block standing on a place cuts a notch into what is seen of it).
3. Each face is read in its own normalized frame (the minimum-area rectangle around it):
   the outside shape from how much of that rectangle it fills (a square 1, a disc pi/4),
   the size from its height and side lengths in millimetres, the bounding color from the
   chroma (R - G) / (R + G + B) of the outer ring, the background color from that of the
   inner ring, and the inside shape from how much of its own rectangle the white decal at
   the center fills, as for the outside shape (its outline traced with sub-pixel detail:
   the decal may be a few pixels wide), beside one over its width in pixels (the blur
   rounds a small square decal's corners).
4. The features become scores in :mod:`.scores` (fitted logistic models).

Positions are the face's center in the table frame (metres): x and y where its ray meets
the face's plane, z the face's height over the table.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from . import scores
from .calibration import Calibration

TALL = 0.012          # m over the table: a block's pixels (blocks are 26 mm or more)
FLAT = 0.003          # m: a place's pixels (its top lies 6 mm up)
LAYERS = 0.0026       # m: a face's rim lies this far below its inner face and decal
MIN_PIXELS = {"block": 150, "place": 3000}
PRIOR_TOP = {"block": 0.034, "place": 0.0064}   # m, face heights assumed without depth
SIZE_SPLIT = {"block": (34.2, 31.0), "place": (197.0, 143.0)}   # mm: the features' zeros
ROUND_FILL = 0.89     # a face filling less of its rectangle than this is taken as round
RIM = (0.83, 0.98)    # normalized radius of the ring read for the bounding color
INNER = (0.40, 0.71)  # ... for the background color (its colored pixels: no decal)
DECAL = 0.62          # ... within which the decal is read (a square one's corners: 0.51)
DECAL_PIXELS = 64     # a decal's outline is traced on its box enlarged to about this width
DECAL_ZOOM = 8        # ... by at most this factor
DECAL_SMOOTH = 0.8    # px: the Gaussian that takes the renderer's staircase off it first
KINDS = ("block", "place")


@dataclass(frozen=True)
class SeenObject:
    """
    One object as perceived.

    ``kind`` "block" or "place"; ``bbox`` (center_x, center_y, size_x, size_y) in pixels;
    ``position`` (x, y, z) in metres in the table frame (module docstring); ``hypotheses``:
    attribute -> {value: score}, the two scores in [0, 1] summing to 1.
    """

    kind: str
    bbox: tuple[float, float, float, float]
    position: tuple[float, float, float]
    hypotheses: dict = field(hash=False)

    def best(self, attribute: str) -> tuple[str, float]:
        """Return the most likely value of ``attribute`` and its score."""
        value = max(self.hypotheses[attribute], key=self.hypotheses[attribute].get)
        return value, self.hypotheses[attribute][value]

    def reading(self) -> dict[str, str]:
        """Return attribute -> its most likely value."""
        return {a: self.best(a)[0] for a in self.hypotheses}


@dataclass(frozen=True)
class Reading:
    """What :func:`read_features` measured of one object (the scores' inputs)."""

    kind: str
    bbox: tuple[float, float, float, float]
    position: tuple[float, float, float]
    features: dict = field(hash=False)


# --------------------------------------------------------------------------- inputs

def _check(rgb, depth, calibration):
    if not isinstance(calibration, Calibration):
        raise TypeError("calibration must be a pbd_sim.perception.Calibration")
    shape = (calibration.height, calibration.width)
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.shape != shape + (3,):
        raise ValueError(f"the image must be {shape[0]} x {shape[1]} x 3 uint8 (the "
                         f"calibration's size), not {'x'.join(map(str, rgb.shape))[:40]} "
                         f"{rgb.dtype}")
    if depth is not None:
        depth = np.asarray(depth)
        if depth.shape != shape or depth.dtype.kind != "f":
            raise ValueError(f"the depth image must be {shape[0]} x {shape[1]} floats "
                             f"(metres), not {'x'.join(map(str, depth.shape))[:40]} "
                             f"{depth.dtype}")
        depth = depth.astype(np.float32, copy=False)
    return np.ascontiguousarray(rgb), depth


class _Grid:
    """Per-pixel ray terms of one calibration: height = depth * az + tz."""

    def __init__(self, cal: Calibration):
        v, u = np.mgrid[0:cal.height, 0:cal.width].astype(np.float32)
        rays = cal.rays(u, v)
        self.u, self.v = u, v
        self.az = rays[..., 2].astype(np.float32)
        self.tz = np.float32(cal.table_from_camera[2, 3])
        # every other pixel: where the objects are looked for
        self.u2, self.v2, self.az2 = (np.ascontiguousarray(a[::2, ::2])
                                      for a in (u, v, self.az))


_GRIDS: dict[bytes, _Grid] = {}


def _grid(cal: Calibration) -> _Grid:
    key = cal.key()
    if key not in _GRIDS:
        if len(_GRIDS) >= 4:
            _GRIDS.pop(next(iter(_GRIDS)))
        _GRIDS[key] = _Grid(cal)
    return _GRIDS[key]


# --------------------------------------------------------------------------- heights

def _table_plane(h2: np.ndarray, grid: _Grid):
    """
    Fit the table plane to the half-resolution heights ``h2``.

    Returns the plane's coefficients (c0 + c1 u + c2 v, full-resolution pixels), the
    smoothed heights over it, and the noise sigma of the raw heights.
    """
    smooth = cv2.blur(h2, (3, 3))
    sub, raw = smooth[2::4, 2::4].ravel(), h2[2::4, 2::4].ravel()
    us, vs = grid.u2[2::4, 2::4].ravel(), grid.v2[2::4, 2::4].ravel()
    design = np.column_stack([np.ones_like(us), us, vs]).astype(np.float64)
    coef = np.array([np.median(sub), 0.0, 0.0])
    for tolerance in (0.004, 0.0015):
        inliers = np.abs(sub - design @ coef) < tolerance
        if inliers.sum() < 50:
            break
        coef = np.linalg.lstsq(design[inliers], sub[inliers], rcond=None)[0]
    residual = (raw - design @ coef)[np.abs(sub - design @ coef) < 0.0015]
    sigma = 1.4826 * float(np.median(np.abs(residual - np.median(residual)))) \
        if residual.size else 0.0
    plane2 = (coef[0] + coef[1] * grid.u2 + coef[2] * grid.v2).astype(np.float32)
    return coef, smooth - plane2, sigma


def _patch_heights(depth, grid, sl, coef):
    """Full-resolution heights of a patch in the calibrated frame, and the table plane there."""
    d = depth[sl]
    h = np.where(np.isfinite(d) & (d > 0), d * grid.az[sl] + grid.tz, 0.0).astype(np.float32)
    plane = (coef[0] + coef[1] * grid.u[sl] + coef[2] * grid.v[sl]).astype(np.float32)
    return h, plane


def _largest(mask: np.ndarray):
    """Return the outer contour of the largest region of ``mask`` (uint8), or None."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea) if contours else None


# --------------------------------------------------------------------------- one face

def _fill(outline) -> tuple[float, tuple]:
    """How much of its minimum-area rectangle a contour fills (1 square, pi/4 round), and it."""
    rect = cv2.minAreaRect(outline)
    (_, _), (rw, rh), _ = rect
    # pixels inside the outline: the polygon's area plus half its perimeter (+1), over the
    # rectangle's pixel-edge area
    area = cv2.contourArea(outline) + cv2.arcLength(outline, True) / 2 + 1
    return area / ((rw + 1.0) * (rh + 1.0)), rect


def _decal_fill(minc, zone, inner_level) -> tuple[float, float]:
    """
    How much of its rectangle the white decal in ``zone`` fills (as :func:`_fill`), and 1/width.

    White is above halfway between the inner ring's level and the decal's own (the median of
    what is brighter than halfway to the brightest): light and gloss shade a decal, they do
    not halve it. The outline is that level's contour with sub-pixel detail: the decal's
    box is enlarged (bilinear) to about :data:`DECAL_PIXELS` across before it is cut at the
    level, after a Gaussian of :data:`DECAL_SMOOTH` pixels has taken the staircase off the
    edge (the renderer does not anti-alias). A decal a few pixels wide cut at the camera's
    own pixels is a staircase whose fill depends on where its edge falls between pixel
    centres: a disc 8 pixels wide filled 0.78 to 0.91 of its box that way, near what a
    square fills. The second number is one over the decal's width in the camera's pixels:
    the blur rounds the corners of a square decal the more, the fewer pixels it spans, so
    the fill that tells square from round depends on it.
    """
    values = minc[zone]
    if values.size == 0:
        return ROUND_FILL, 0.0
    lo = float(np.median(inner_level)) if inner_level.size else float(np.percentile(values, 20))
    halfway = (lo + float(np.percentile(values, 97))) / 2
    hi = float(np.median(values[values >= halfway]))
    level = (lo + hi) / 2
    outline = _largest(((minc > level) & zone).astype(np.uint8))
    if outline is None or len(outline) < 3:
        return ROUND_FILL, 0.0
    x, y, w, h = cv2.boundingRect(outline)
    x0, y0 = max(x - 2, 0), max(y - 2, 0)
    box = (slice(y0, min(y + h + 2, minc.shape[0])), slice(x0, min(x + w + 2, minc.shape[1])))
    k = int(min(DECAL_ZOOM, max(1, np.ceil(DECAL_PIXELS / max(w, h)))))
    grey = cv2.GaussianBlur(minc, (0, 0), DECAL_SMOOTH)[box]
    inside = zone[box].astype(np.uint8)
    if k > 1:
        grey = cv2.resize(grey, None, fx=k, fy=k, interpolation=cv2.INTER_LINEAR)
        inside = cv2.resize(inside, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)
    outline = _largest(((grey > level) & inside.astype(bool)).astype(np.uint8))
    if outline is None or len(outline) < 3:
        return ROUND_FILL, 0.0
    # its convex hull: a block standing in front of a decal cuts a notch, not a corner
    fill, (_, (rw, rh), _) = _fill(cv2.convexHull(outline))
    return fill, k / (max(rw, rh) + 1.0)


def _radius(seen_shape, x0, y0, step, center, half, angle, round_face):
    """Return the normalized radius, in the face's frame, of patch pixels [y0::step, x0::step]."""
    v, u = np.ogrid[y0:seen_shape[0]:step, x0:seen_shape[1]:step]
    c, s = np.cos(angle), np.sin(angle)
    du, dv = u - center[0], v - center[1]
    xr = (du * c + dv * s) / half[0]
    yr = (dv * c - du * s) / half[1]
    return np.sqrt(xr * xr + yr * yr) if round_face else np.maximum(np.abs(xr), np.abs(yr))


def _read_face(kind, seen, rgb, x0, y0, z_raw, z_table, scale, cal, decal_seen=None):
    """
    Features, bbox and position of one face.

    ``seen`` is the face's visible pixels in a patch whose corner is (x0, y0) in the image;
    ``z_raw`` the face's height in the calibrated table frame (for the rays), ``z_table``
    its height over the table as seen, ``scale`` millimetres per pixel on the face;
    ``decal_seen`` the pixels where the decal may be read (default ``seen``).
    Colors are read on every ``step``-th pixel of large faces (places), the decal at full
    resolution in the window around the center that can hold it.
    """
    outline = _largest(seen.astype(np.uint8))
    if kind == "place":
        outline = cv2.convexHull(outline)
    fill, ((rcx, rcy), (rw, rh), angle_deg) = _fill(outline)
    rw, rh = rw + 1.0, rh + 1.0                      # pixel centers -> pixel edges
    m = cv2.moments(outline)
    cu, cv_ = (m["m10"] / m["m00"], m["m01"] / m["m00"]) if m["m00"] > 0 else (rcx, rcy)
    angle = np.radians(angle_deg)
    round_face = fill < ROUND_FILL
    half = (rw / 2, rh / 2)
    step = 2 if kind == "place" else 1
    radius = _radius(seen.shape, 0, 0, step, (rcx, rcy), half, angle, round_face)
    sub = seen[::step, ::step]
    px = rgb[::step, ::step].astype(np.float32)
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    chroma = (r - g) / (r + g + b + 3.0)
    # colored pixels only: no white decal, black line, grey table or pixel between them
    hi_c = np.maximum(np.maximum(r, g), b)
    colored = sub & (hi_c - np.minimum(np.minimum(r, g), b) > 0.45 * (hi_c + 1.0))
    rim = colored & (radius >= RIM[0]) & (radius <= RIM[1])
    inner = colored & (radius >= INNER[0]) & (radius <= INNER[1])
    # the decal's window, at full resolution
    reach = DECAL * max(half) + 2
    wx0, wy0 = max(int(rcx - reach), 0), max(int(rcy - reach), 0)
    wx1, wy1 = min(int(rcx + reach) + 2, seen.shape[1]), min(int(rcy + reach) + 2, seen.shape[0])
    window = (slice(wy0, wy1), slice(wx0, wx1))
    near = _radius((wy1, wx1), wx0, wy0, 1, (rcx, rcy), half, angle, round_face) < DECAL
    zone = (seen if decal_seen is None else decal_seen)[window] & near
    w = rgb[window]
    minc = np.minimum(np.minimum(w[..., 0], w[..., 1]), w[..., 2]).astype(np.float32)
    inner_level = np.minimum(np.minimum(r[inner], g[inner]), b[inner])

    def green(ring):
        return -float(np.median(chroma[ring])) if ring.any() else 0.0

    long_side, short_side = max(rw, rh) * scale, min(rw, rh) * scale
    split = SIZE_SPLIT[kind]
    if kind == "block":
        size = (z_table * 1000.0 - split[0] if np.isfinite(z_table) else 0.0,
                np.sqrt(rw * rh) * scale - split[1])
    else:
        size = (long_side - split[0], short_side - split[1])
    features = {"background_color": (green(inner),), "bounding_color": (green(rim),),
                "outside_shape": (fill,),
                "inside_shape": _decal_fill(minc, zone, inner_level),
                "size": size}
    ctr = cal.on_plane(cu + x0, cv_ + y0, z_raw)
    z = z_table if np.isfinite(z_table) else PRIOR_TOP[kind]
    bx, by, bw, bh = cv2.boundingRect(outline)
    bbox = (bx + (bw - 1) / 2 + x0, by + (bh - 1) / 2 + y0, float(bw), float(bh))
    return Reading(kind, tuple(float(b) for b in bbox),
                   (float(ctr[0]), float(ctr[1]), float(z)), features)


def _patch(stats, i, shape, pad=3, scale=1):
    """Corner and slices of component ``i``'s box (its stats at 1/``scale``) with a margin."""
    x, y, w, h = (int(v) * scale for v in stats[i, :4])
    x0, y0 = max(x - pad, 0), max(y - pad, 0)
    x1, y1 = min(x + w + pad, shape[1]), min(y + h + pad, shape[0])
    return x0, y0, (slice(y0, y1), slice(x0, x1))


def _region(mask: np.ndarray) -> np.ndarray:
    """Return the pixels of ``mask`` (uint8) inside its largest outer contour (holes kept)."""
    outline = _largest(mask)
    region = np.zeros_like(mask)
    if outline is not None:
        cv2.drawContours(region, [outline], -1, 1, -1)
    return region.astype(bool) & mask.astype(bool)


# --------------------------------------------------------------------------- frames

def _with_depth(rgb, depth, cal):
    """
    Blocks and places of an RGB-D frame (module docstring).

    Objects are looked for at half resolution and read at full resolution in their patch.
    """
    grid = _grid(cal)
    d2 = depth[::2, ::2]
    h2 = np.where(np.isfinite(d2) & (d2 > 0), d2 * grid.az2 + grid.tz, 0.0).astype(np.float32)
    coef, hs2, sigma = _table_plane(h2, grid)
    f = 0.5 * (cal.k[0, 0] + cal.k[1, 1])
    shape = depth.shape
    readings = []
    tall2 = (hs2 > TALL).astype(np.uint8)
    n, labels2, stats, _ = cv2.connectedComponentsWithStats(tall2, connectivity=8)
    # the face's layers (rim to decal) lie within LAYERS of its top; a 3 x 3 median's
    # noise is about 0.6 sigma
    tolerance = LAYERS + 0.0008 + 2.5 * 0.6 * sigma
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < MIN_PIXELS["block"] / 4:
            continue
        x0, y0, sl = _patch(stats, i, shape, pad=4, scale=2)
        h, plane = _patch_heights(depth, grid, sl, coef)
        heights = cv2.medianBlur(h, 3) - plane
        # this component only (blocks on one place may come close), at full resolution
        mine = np.repeat(np.repeat(labels2[y0 // 2:(sl[0].stop + 1) // 2,
                                           x0 // 2:(sl[1].stop + 1) // 2] == i, 2, 0), 2, 1)
        mine = mine[y0 % 2:y0 % 2 + h.shape[0], x0 % 2:x0 % 2 + h.shape[1]]
        mine = cv2.dilate(mine.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        tall = ((heights > TALL) & mine).astype(np.uint8)
        contours, _ = cv2.findContours(tall, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        for outline in contours:     # two blocks close together: one component, two parts
            if cv2.contourArea(outline) < MIN_PIXELS["block"] / 2:
                continue
            region = np.zeros_like(tall)
            cv2.drawContours(region, [outline], -1, 1, -1)
            part = region.astype(bool) & tall.astype(bool)
            level = float(np.percentile(heights[part], 90))
            top = (part & (heights > level - tolerance)).astype(np.uint8)
            faces, _ = cv2.findContours(top, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            for face in faces:       # blocks side by side, of one size: a face each
                if cv2.contourArea(face) < MIN_PIXELS["block"] / 4:
                    continue
                seen = np.zeros_like(top)
                cv2.drawContours(seen, [face], -1, 1, -1)
                seen = seen.astype(bool) & top.astype(bool)
                z_table = float(np.median(heights[seen]))
                z_raw = float(np.median(h[seen]))
                scale = 1000.0 * float(np.median(depth[sl][seen])) / f
                readings.append(_read_face("block", seen, rgb[sl], x0, y0, z_raw, z_table,
                                           scale, cal))
    near_blocks = cv2.dilate(tall2, np.ones((5, 5), np.uint8)).astype(bool)
    flat2 = ((hs2 > FLAT) & (hs2 < TALL) & ~near_blocks).astype(np.uint8)
    flat2 = cv2.morphologyEx(flat2, cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(flat2, connectivity=8)
    square = np.ones((11, 11), np.uint8)
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < MIN_PIXELS["place"] / 4:
            continue
        x0, y0, sl = _patch(stats, i, shape, pad=4, scale=2)
        h, plane = _patch_heights(depth, grid, sl, coef)
        smooth = cv2.blur(h, (5, 5)) - plane
        tall = (cv2.medianBlur(h, 3) - plane > TALL).astype(np.uint8)
        flat = ((smooth > FLAT) & (smooth < TALL)
                & ~cv2.dilate(tall, square).astype(bool)).astype(np.uint8)
        seen = _region(cv2.morphologyEx(flat, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)))
        if seen.sum() < MIN_PIXELS["place"]:
            continue
        every = (slice(None, None, 3), slice(None, None, 3))   # a ninth of a large face
        few = seen[every]
        z_table = float(np.median(smooth[every][few]))
        z_raw = float(np.median(h[every][few]))
        scale = 1000.0 * float(np.median(depth[sl][every][few])) / f
        # the decal may lie nearer a block than the places' margin around blocks
        readings.append(_read_face("place", seen, rgb[sl], x0, y0, z_raw, z_table, scale,
                                   cal, decal_seen=~tall.astype(bool)))
    return readings


def _without_depth(rgb, cal):
    """Objects by their color (saturated against the grey table), on assumed heights."""
    px = rgb.astype(np.int16)
    hi, lo = px.max(axis=2), px.min(axis=2)
    colored = ((hi - lo) > 0.3 * (hi + 1)).astype(np.uint8)
    colored = cv2.morphologyEx(colored, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    contours, _ = cv2.findContours(colored, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = np.zeros_like(colored)
    cv2.drawContours(filled, contours, -1, 1, -1)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(filled, connectivity=8)
    f = 0.5 * (cal.k[0, 0] + cal.k[1, 1])
    readings = []
    for i in range(1, n):
        area = stats[i, cv2.CC_STAT_AREA]
        if area < MIN_PIXELS["block"]:
            continue
        kind = "place" if area >= MIN_PIXELS["place"] else "block"
        x0, y0, sl = _patch(stats, i, colored.shape)
        seen = labels[sl] == i
        cu, cv_ = stats[i, 0] + stats[i, 2] / 2, stats[i, 1] + stats[i, 3] / 2
        # along the optical axis: the rays have unit optical z
        distance = float((PRIOR_TOP[kind] - cal.table_from_camera[2, 3]) / cal.rays(cu, cv_)[2])
        readings.append(_read_face(kind, seen, rgb[sl], x0, y0, PRIOR_TOP[kind], np.nan,
                                   1000.0 * distance / f, cal))
    return readings


def read_features(rgb, depth, calibration: Calibration) -> list[Reading]:
    """Measure what :func:`perceive` scores, for every object (to fit the scores on)."""
    rgb, depth = _check(rgb, depth, calibration)
    readings = (_with_depth(rgb, depth, calibration) if depth is not None
                else _without_depth(rgb, calibration))
    return sorted(readings, key=lambda r: (KINDS.index(r.kind), r.bbox[1], r.bbox[0]))


def perceive(rgb, depth, calibration: Calibration, weights=None) -> list[SeenObject]:
    """
    Every block and place of the frame (module docstring), blocks first, then top to bottom.

    ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) metres along the optical axis or None (the
    table plane and the objects' colors then; a block standing on a place is not seen),
    ``calibration`` the camera's. ``weights`` overrides the fitted score models.
    """
    return [SeenObject(r.kind, r.bbox, r.position, scores.hypotheses(r.kind, r.features,
                                                                     weights))
            for r in read_features(rgb, depth, calibration)]
