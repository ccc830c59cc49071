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
   inner ring, and the inside shape from the white decal at the center, compared with a
   rectangle and an ellipse of the decal's own second moments.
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
MIN_PIXELS = {"block": 150, "place": 3000}
PRIOR_TOP = {"block": 0.034, "place": 0.0064}   # m, face heights assumed without depth
SIZE_SPLIT = {"block": (34.2, 31.0), "place": (197.0, 143.0)}   # mm: the features' zeros
ROUND_FILL = 0.89     # a face filling less of its rectangle than this is taken as round
RIM = (0.84, 0.97)    # normalized radius of the ring read for the bounding color
INNER = (0.55, 0.70)  # ... for the background color (outside any decal)
DECAL = 0.52          # ... within which the decal is read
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


_GRIDS: dict[bytes, _Grid] = {}


def _grid(cal: Calibration) -> _Grid:
    key = cal.key()
    if key not in _GRIDS:
        if len(_GRIDS) >= 4:
            _GRIDS.pop(next(iter(_GRIDS)))
        _GRIDS[key] = _Grid(cal)
    return _GRIDS[key]


# --------------------------------------------------------------------------- heights

def _table_plane(h: np.ndarray, grid: _Grid):
    """Fit the table plane to the heights: (plane image, noise sigma of the raw heights)."""
    smooth = cv2.blur(h, (5, 5))
    sub, raw = smooth[4::8, 4::8].ravel(), h[4::8, 4::8].ravel()
    us, vs = grid.u[4::8, 4::8].ravel(), grid.v[4::8, 4::8].ravel()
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
    plane = (coef[0] + coef[1] * grid.u + coef[2] * grid.v).astype(np.float32)
    return smooth - plane, plane, sigma


def _largest(mask: np.ndarray):
    """Return the outer contour of the largest region of ``mask`` (uint8), or None."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea) if contours else None


# --------------------------------------------------------------------------- one face

def _decal_margin(minc, zone, inner, angle):
    """(rectangle error - ellipse error) / sum for the white decal in ``zone``: > 0 round."""
    lo = float(np.median(minc[inner])) if inner.any() else float(np.percentile(minc[zone], 20))
    hi = float(np.percentile(minc[zone], 97)) if zone.any() else lo
    if hi - lo < 10:
        hi = lo + 10
    w = np.clip((minc - lo) / (hi - lo), 0.0, 1.0) * zone
    total = float(w.sum())
    if total < 1.0:
        return 0.0
    ys, xs = np.nonzero(zone)
    ww = w[ys, xs]
    mx, my = float((ww * xs).sum() / total), float((ww * ys).sum() / total)
    c, s = np.cos(angle), np.sin(angle)
    xr = (xs - mx) * c + (ys - my) * s
    yr = -(xs - mx) * s + (ys - my) * c
    vx = max(float((ww * xr * xr).sum() / total), 0.25)
    vy = max(float((ww * yr * yr).sum() / total), 0.25)
    ramp = 1.5
    ar, br = np.sqrt(3 * vx), np.sqrt(3 * vy)
    d_rect = np.maximum(np.abs(xr) - ar, np.abs(yr) - br)
    ae, be = 2 * np.sqrt(vx), 2 * np.sqrt(vy)
    d_ell = (np.sqrt((xr / ae) ** 2 + (yr / be) ** 2) - 1.0) * np.sqrt(ae * be)
    e_rect = float(((ww - np.clip(0.5 - d_rect / ramp, 0, 1)) ** 2).sum())
    e_ell = float(((ww - np.clip(0.5 - d_ell / ramp, 0, 1)) ** 2).sum())
    return (e_rect - e_ell) / (e_rect + e_ell + 1e-9)


def _read_face(kind, seen, rgb, x0, y0, z_raw, z_table, scale, cal):
    """
    Features, bbox and position of one face.

    ``seen`` is the face's visible pixels in a patch whose corner is (x0, y0) in the image;
    ``z_raw`` the face's height in the calibrated table frame (for the rays), ``z_table``
    its height over the table as seen, ``scale`` millimetres per pixel on the face.
    """
    outline = _largest(seen.astype(np.uint8))
    if kind == "place":
        outline = cv2.convexHull(outline)
    face = np.zeros(seen.shape, np.uint8)
    cv2.drawContours(face, [outline], -1, 1, -1)
    (rcx, rcy), (rw, rh), angle_deg = cv2.minAreaRect(outline)
    rw, rh = rw + 1.0, rh + 1.0                      # pixel centers -> pixel edges
    area = float(face.sum())
    fill = area / (rw * rh)
    m = cv2.moments(face, binaryImage=True)
    cu, cv_ = m["m10"] / m["m00"], m["m01"] / m["m00"]
    # normalized radius of every patch pixel in the face's own frame
    angle = np.radians(angle_deg)
    v, u = np.mgrid[0:seen.shape[0], 0:seen.shape[1]].astype(np.float32)
    c, s = np.cos(angle), np.sin(angle)
    xr = ((u - rcx) * c + (v - rcy) * s) / (rw / 2)
    yr = (-(u - rcx) * s + (v - rcy) * c) / (rh / 2)
    radius = np.sqrt(xr * xr + yr * yr) if fill < ROUND_FILL else \
        np.maximum(np.abs(xr), np.abs(yr))
    px = rgb.astype(np.float32)
    chroma = (px[..., 0] - px[..., 1]) / (px.sum(axis=2) + 3.0)
    minc = px.min(axis=2)
    rim = seen & (radius >= RIM[0]) & (radius <= RIM[1])
    inner = seen & (radius >= INNER[0]) & (radius <= INNER[1])
    zone = seen & (radius < DECAL)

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
                "inside_shape": (_decal_margin(minc, zone, inner, angle),),
                "size": size}
    ctr = cal.on_plane(cu + x0, cv_ + y0, z_raw)
    z = z_table if np.isfinite(z_table) else PRIOR_TOP[kind]
    xs, ys = np.nonzero(face.T)        # columns, rows of the face
    bbox = ((xs.min() + xs.max()) / 2 + x0, (ys.min() + ys.max()) / 2 + y0,
            float(xs.max() - xs.min() + 1), float(ys.max() - ys.min() + 1))
    return Reading(kind, tuple(float(b) for b in bbox),
                   (float(ctr[0]), float(ctr[1]), float(z)), features)


def _patch(stats, i, shape, pad=3):
    x, y, w, h = (int(v) for v in stats[i, :4])
    x0, y0 = max(x - pad, 0), max(y - pad, 0)
    x1, y1 = min(x + w + pad, shape[1]), min(y + h + pad, shape[0])
    return x0, y0, (slice(y0, y1), slice(x0, x1))


# --------------------------------------------------------------------------- frames

def _with_depth(rgb, depth, cal):
    grid = _grid(cal)
    valid = np.isfinite(depth) & (depth > 0)
    h = np.where(valid, depth * grid.az + grid.tz, 0.0).astype(np.float32)
    hs, plane, sigma = _table_plane(h, grid)
    hm = cv2.medianBlur(h, 3) - plane
    f = 0.5 * (cal.k[0, 0] + cal.k[1, 1])
    readings = []
    tall = (hs > TALL).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(tall, connectivity=8)
    tolerance = 0.0015 + 2.5 * 0.6 * sigma          # a 3 x 3 median's noise: about 0.6 sigma
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < MIN_PIXELS["block"]:
            continue
        x0, y0, sl = _patch(stats, i, h.shape)
        part = labels[sl] == i
        heights = hm[sl]
        level = float(np.percentile(heights[part], 90))
        top = (part & (heights > level - tolerance)).astype(np.uint8)
        outline = _largest(top)
        if outline is None or cv2.contourArea(outline) < MIN_PIXELS["block"] / 4:
            continue
        face = np.zeros_like(top)
        cv2.drawContours(face, [outline], -1, 1, -1)
        seen = face.astype(bool) & part
        z_table = float(np.median(heights[seen]))
        z_raw = float(np.median(h[sl][seen]))
        scale = 1000.0 * float(np.median(depth[sl][seen])) / f
        readings.append(_read_face("block", seen, rgb[sl], x0, y0, z_raw, z_table, scale,
                                   cal))
    near_blocks = cv2.dilate(tall, np.ones((11, 11), np.uint8)).astype(bool)
    flat = ((hs > FLAT) & (hs < TALL) & ~near_blocks).astype(np.uint8)
    flat = cv2.morphologyEx(flat, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(flat, connectivity=8)
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < MIN_PIXELS["place"]:
            continue
        x0, y0, sl = _patch(stats, i, h.shape)
        seen = labels[sl] == i
        z_table = float(np.median(hm[sl][seen]))
        z_raw = float(np.median(h[sl][seen]))
        scale = 1000.0 * float(np.median(depth[sl][seen])) / f
        readings.append(_read_face("place", seen, rgb[sl], x0, y0, z_raw, z_table, scale,
                                   cal))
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
