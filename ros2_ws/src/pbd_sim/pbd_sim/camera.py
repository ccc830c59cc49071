"""
The robot's camera: a calibrated RGB-D camera on a fixed mount over the table.

:class:`CameraModel` is a pinhole camera (square pixels, no distortion) whose optical frame
(x right, y down, z forward, ROS's ``*_optical`` convention) sits at ``table_from_camera``
in the table frame (= the world frame; the table top is ``z = 0``). :data:`NOMINAL_CAMERA`
looks straight down from 0.65 m over the middle of the layout (:mod:`pbd_sim.layout`) and
sees every block home and every place with a margin, at 640 x 480 and fx = fy = 600 (about
1 mm of table a pixel); the far side of the table (+x) is at the top of the image and the
blocks (+y) on the left, as in the ``top`` picture of :mod:`pbd_sim.render`.

Pixel convention: ``u = fx X / Z + cx`` gives the *center* of pixel column ``u`` at integer
``u`` (ROS's CameraInfo convention), so the nominal principal point is (319.5, 239.5), the
middle of the image. :meth:`CameraModel.projection_matrix` builds pybullet's (OpenGL's)
projection from K so that this holds for any K (tests/pbd_sim/test_camera.py checks it
against a rendered point). The depth image is metres along the optical axis, converted from
the renderer's non-linear buffer ``d``: ``z = far near / (far - (far - near) d)``.

Appearance: how a camera preset of :data:`CAMERA_NOISE` varies the look of a scene, all of
it drawn by :func:`sample_appearance` from a seeded generator:

- ``none``: the nominal look (exact colors, no noise, the camera where it is calibrated);
- ``realistic``: light direction and intensity, each object's shade (every channel shifted
  by up to 0.04, so no two objects share an exact RGB), pixel noise (sigma 2 of 255), slight
  blur (sigma 0.6 px), depth noise (1 mm), and the camera's true pose off its calibration
  by up to :data:`CALIBRATION_ERROR` (1.5 mm along each axis, 0.15 degrees about each);
- ``hard``: dim light (40-60 % intensity), shades up to 0.08, noise sigma 6, blur 1.0 px,
  depth noise 2.5 mm, calibration error up to 4 mm and 0.4 degrees, and the pieces built
  with :data:`pbd_sim.layout.NEAR_SIZES` (small decals, sizes near each other), so some
  readings go wrong.

The published calibration is always the nominal one; the true pose error is the camera's
secret, as on a real mount.

Renderer: :func:`renderer_name` chooses once per client: ``"auto"`` takes pybullet's EGL
renderer plugin where it loads (Mesa's software GL here) and no other client of the process
renders with it, and TinyRenderer otherwise, and says which (for /diagnostics); the world's
default is TinyRenderer, whose frames repeat exactly (EGL on llvmpipe differs in a few
pixels from run to run). The segmentation buffer is rendered only when asked
(:func:`render_frame` ``segmentation=True``): it is the simulator's truth, for the
benchmark's scoring, never for perception.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import weakref

import numpy as np

from . import bodies
from .layout import Geometry, NEAR_SIZES, NOMINAL
from .rotations import rotation_from_vector

CAMERA_NOISE = ("none", "realistic", "hard")
# The stated calibration error of each preset: (mm along each axis, degrees about each axis);
# the true camera pose differs from the published one by at most this much.
CALIBRATION_ERROR = {"none": (0.0, 0.0), "realistic": (1.5, 0.15), "hard": (4.0, 0.4)}
RENDERERS = ("egl", "tiny")
RENDERER_CHOICES = ("auto",) + RENDERERS
# where each renderer draws a point, in pixels, against an exact pinhole camera (u, v)
PIXEL_SHIFT = {"egl": (0.0, 0.0), "tiny": (0.5, -0.5)}


def pose_matrix(rotation, translation) -> np.ndarray:
    """4 x 4 homogeneous transform from a 3 x 3 rotation and a translation."""
    pose = np.eye(4)
    pose[:3, :3] = np.asarray(rotation, dtype=float)
    pose[:3, 3] = np.asarray(translation, dtype=float)
    return pose


# Looking down: optical x = -y of the table (blocks on the left), y = -x (far side up), z down.
_DOWN = ((0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, -1.0))
NOMINAL_MOUNT = tuple(pose_matrix(_DOWN, (0.455, -0.09, 0.65)).ravel())


@dataclass(frozen=True)
class CameraModel:
    """
    A calibrated pinhole camera (module docstring): intrinsics and its pose in the table frame.

    ``table_from_camera`` is given as a 4 x 4 array or 16 numbers (row-major) and kept as a
    tuple of 16 floats; :meth:`pose` gives it back as an array.
    """

    width: int = 640
    height: int = 480
    fx: float = 600.0
    fy: float = 600.0
    cx: float = 319.5
    cy: float = 239.5
    near: float = 0.1
    far: float = 2.0
    table_from_camera: tuple = NOMINAL_MOUNT
    frame_id: str = "pbd_camera_optical"

    def __post_init__(self):
        pose = np.asarray(self.table_from_camera, dtype=float).reshape(4, 4)
        object.__setattr__(self, "table_from_camera", tuple(float(v) for v in pose.ravel()))

    def pose(self) -> np.ndarray:
        """Return the optical frame's pose in the table frame, 4 x 4."""
        return np.array(self.table_from_camera).reshape(4, 4)

    def K(self) -> np.ndarray:  # noqa: N802 - the camera matrix's usual name
        """Return the 3 x 3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def P(self) -> np.ndarray:  # noqa: N802
        """Return the 3 x 4 projection matrix of a mono camera: [K | 0]."""
        return np.hstack([self.K(), np.zeros((3, 1))])

    def camera_info_fields(self) -> dict:
        """Return the fields of a ``sensor_msgs/CameraInfo`` for this camera (plain lists)."""
        return {"width": self.width, "height": self.height,
                "k": [float(v) for v in self.K().ravel()],
                "p": [float(v) for v in self.P().ravel()],
                "d": [0.0] * 5, "r": [float(v) for v in np.eye(3).ravel()],
                "distortion_model": "plumb_bob"}

    def project(self, points, table_from_camera=None) -> np.ndarray:
        """Pixels (u, v) of table points (n, 3) (pixel centers at integers; module docstring)."""
        pose = self.pose() if table_from_camera is None else np.asarray(table_from_camera)
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        cam = (pts - pose[:3, 3]) @ pose[:3, :3]            # R^T (p - t), row by row
        uvw = cam @ self.K().T
        return uvw[:, :2] / uvw[:, 2:3]

    def view_matrix(self, table_from_camera=None) -> list[float]:
        """Return pybullet's view matrix (column-major) of the camera at ``table_from_camera``."""
        pose = self.pose() if table_from_camera is None else np.asarray(table_from_camera)
        gl_from_optical = np.diag([1.0, -1.0, -1.0, 1.0])   # OpenGL looks along -z, y up
        view = gl_from_optical @ np.linalg.inv(pose)
        return [float(v) for v in view.T.ravel()]

    def projection_matrix(self, renderer: str = "egl") -> list[float]:
        """
        Return pybullet's projection matrix (column-major) of K, near and far.

        OpenGL (the EGL renderer) samples pixel centers; TinyRenderer draws everything half a
        pixel right and up of that (measured: tests/pbd_sim/test_camera.py), so its matrix
        is shifted back by :data:`PIXEL_SHIFT` and both renderers put a point where K says.
        """
        dx, dy = PIXEL_SHIFT[renderer]
        w, h, n, f = self.width, self.height, self.near, self.far
        proj = np.zeros((4, 4))
        proj[0, 0] = 2 * self.fx / w
        proj[0, 2] = 1 - 2 * (self.cx - dx + 0.5) / w
        proj[1, 1] = 2 * self.fy / h
        proj[1, 2] = 2 * (self.cy - dy + 0.5) / h - 1
        proj[2, 2] = -(f + n) / (f - n)
        proj[2, 3] = -2 * f * n / (f - n)
        proj[3, 2] = -1.0
        return [float(v) for v in proj.T.ravel()]

    def depth_from_buffer(self, buffer) -> np.ndarray:
        """Metres along the optical axis from the renderer's depth buffer in [0, 1]."""
        d = np.asarray(buffer, dtype=np.float64)
        return (self.far * self.near / (self.far - (self.far - self.near) * d)).astype(np.float32)


NOMINAL_CAMERA = CameraModel()


@dataclass(frozen=True)
class Appearance:
    """
    How one scene looks to the camera under a preset (module docstring).

    ``light_direction`` points towards the light (table frame); ``light_intensity`` scales
    the image; ``shades`` holds (object id, (dr, dg, db)) shifts of its colors;
    ``noise_sigma`` is the pixel noise (grey levels of 255), ``blur_sigma`` the blur
    (pixels), ``depth_noise`` the depth noise (metres); the camera's true pose is its
    calibrated pose moved by ``pose_error_mm`` and turned by ``pose_error_deg`` (a rotation
    vector in degrees), both in the optical frame. ``geometry`` is the size of the pieces;
    ``seed`` seeds the pixel noise.
    """

    preset: str = "none"
    light_direction: tuple[float, float, float] = (0.3, 0.6, 1.0)
    light_intensity: float = 1.0
    shades: tuple = ()
    noise_sigma: float = 0.0
    blur_sigma: float = 0.0
    depth_noise: float = 0.0
    pose_error_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pose_error_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    geometry: Geometry = NOMINAL
    seed: int = 0
    _shade_of: dict = field(default=None, init=False, repr=False, compare=False, hash=False)

    def __post_init__(self):
        if self.preset not in CAMERA_NOISE:
            raise ValueError(f"unknown camera_noise preset {self.preset!r}; choose one of "
                             f"{list(CAMERA_NOISE)}")
        object.__setattr__(self, "_shade_of", {oid: tuple(s) for oid, s in self.shades})

    def shade(self, object_id: str) -> tuple[float, float, float]:
        """Return the color shift of one object (zero for an object it does not name)."""
        return self._shade_of.get(object_id, (0.0, 0.0, 0.0))

    def true_pose(self, camera: CameraModel) -> np.ndarray:
        """Where the camera really is: its calibrated pose moved by the pose error."""
        error = pose_matrix(rotation_from_vector(np.radians(self.pose_error_deg)),
                            np.asarray(self.pose_error_mm) / 1000.0)
        return camera.pose() @ error


NOMINAL_APPEARANCE = Appearance()

# The ranges each preset draws from (module docstring).
_PRESETS = {
    "realistic": {"tilt_deg": 35.0, "intensity": (0.85, 1.10), "shade": 0.04, "noise": 2.0,
                  "blur": 0.6, "depth_noise": 0.001, "geometry": NOMINAL},
    "hard": {"tilt_deg": 60.0, "intensity": (0.40, 0.60), "shade": 0.08, "noise": 6.0,
             "blur": 1.0, "depth_noise": 0.0025, "geometry": NEAR_SIZES},
}


def sample_appearance(preset: str, scene, rng: np.random.Generator) -> Appearance:
    """
    Draw the look of ``scene`` under ``preset`` from ``rng`` (module docstring).

    ``none`` draws nothing and returns the nominal look (its noise seed aside).
    """
    if preset not in CAMERA_NOISE:
        raise ValueError(f"unknown camera_noise preset {preset!r}; choose one of "
                         f"{list(CAMERA_NOISE)}")
    seed = int(rng.integers(0, 2 ** 63 - 1))
    if preset == "none":
        return Appearance(seed=seed)
    ranges = _PRESETS[preset]
    tilt = np.radians(rng.uniform(0.0, ranges["tilt_deg"]))
    turn = rng.uniform(0.0, 2 * np.pi)
    light = (float(np.sin(tilt) * np.cos(turn)), float(np.sin(tilt) * np.sin(turn)),
             float(np.cos(tilt)))
    objects = list(scene.blocks) + list(scene.places)
    offsets = rng.uniform(-ranges["shade"], ranges["shade"], size=(len(objects), 3))
    mm, deg = CALIBRATION_ERROR[preset]
    return Appearance(
        preset=preset, light_direction=light,
        light_intensity=float(rng.uniform(*ranges["intensity"])),
        shades=tuple((o.id, tuple(float(v) for v in d)) for o, d in zip(objects, offsets)),
        noise_sigma=ranges["noise"], blur_sigma=ranges["blur"],
        depth_noise=ranges["depth_noise"],
        pose_error_mm=tuple(float(v) for v in rng.uniform(-mm, mm, 3)),
        pose_error_deg=tuple(float(v) for v in rng.uniform(-deg, deg, 3)),
        geometry=ranges["geometry"], seed=seed)


def apply_appearance(bc, pieces, appearance: Appearance) -> None:
    """Color each of ``pieces`` ((SceneObject, body id) pairs) with its shade in ``appearance``."""
    for obj, body in pieces:
        bodies.paint(bc, body, obj, appearance.shade(obj.id))


# --------------------------------------------------------------------------- rendering

@dataclass(frozen=True)
class Frame:
    """
    One camera frame: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres along z.

    ``segmentation`` (H, W) int32 body ids is there only when asked (the benchmark's truth);
    ``renderer`` says which renderer drew it.
    """

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray | None = None
    renderer: str = "tiny"


# client -> its renderer name ("egl" or "tiny"), decided at its first frame
_RENDERER: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _egl_client():
    """
    Return the connected client of this process that renders with EGL, or None.

    pybullet's EGL plugin serves one client per process: a second client that loads it
    leaves the first rendering empty frames (and the second's close leaves them so), so a
    second client gets TinyRenderer ("auto") or an error ("egl") while the first is
    connected. A client disconnected but not yet collected still has its entry.
    """
    return next((bc for bc, name in list(_RENDERER.items())
                 if name == "egl" and bc.isConnected()), None)


def _load_egl(bc) -> bool:
    """Load the EGL renderer plugin into ``bc``; whether it loaded."""
    try:
        import pkgutil
        loader = pkgutil.get_loader("eglRenderer")
        if loader is None:
            return False
        return bc.loadPlugin(loader.get_filename(), "_eglRendererPlugin") >= 0
    except Exception:   # noqa: BLE001 - any failure means: no EGL here
        return False


def renderer_name(bc, wanted: str | None = None) -> str:
    """
    Return the renderer ``bc``'s camera frames use, "egl" or "tiny" (chosen at the first call).

    ``wanted`` (first call only; later calls must agree or pass None): "auto" loads the
    EGL plugin where it loads and falls back to TinyRenderer, "egl" requires it, "tiny"
    (the default) never loads it. Decide before the client has bodies: the EGL renderer
    draws only bodies created after it loads (:class:`pbd_sim.world.TabletopWorld` decides
    first thing). With EGL loaded, pybullet's getVisualShapeData answers from the plugin,
    whose answers for boxes are not to be trusted; nothing in pbd_sim reads them.

    One client per process renders with EGL at a time (the plugin's limit): while it is
    connected, "auto" gives any other client TinyRenderer and "egl" raises RuntimeError.
    """
    if wanted is not None and wanted not in RENDERER_CHOICES:
        raise ValueError(f"renderer must be one of {list(RENDERER_CHOICES)}, not "
                         f"{str(wanted)[:20]!r}")
    if bc not in _RENDERER:
        wanted = wanted or "tiny"
        held = _egl_client() is not None
        if wanted == "egl" and held:
            raise RuntimeError("another pybullet client of this process renders with EGL "
                               "already (the EGL plugin serves one per process): close it "
                               "first, or ask for 'auto' or 'tiny'")
        loaded = wanted != "tiny" and not held and _load_egl(bc)
        if wanted == "egl" and not loaded:
            raise RuntimeError("the EGL renderer plugin does not load here")
        _RENDERER[bc] = "egl" if loaded else "tiny"
    elif wanted in ("egl", "tiny") and wanted != _RENDERER[bc]:
        raise ValueError(f"this client renders with {_RENDERER[bc]!r} already")
    return _RENDERER[bc]


def capture(bc, width: int, height: int, view_matrix, projection_matrix,
            renderer: str = "tiny", segmentation: bool = False,
            light_direction=(0.3, 0.6, 1.0)):
    """
    One ``getCameraImage``: (rgb (h, w, 3) uint8, depth buffer (h, w), segmentation or None).

    The one place the project calls pybullet's renderer (the pictures of
    :mod:`pbd_sim.render` and the camera frames alike).
    """
    flags = 0 if segmentation else bc.ER_NO_SEGMENTATION_MASK
    _, _, rgba, depth, seg = bc.getCameraImage(
        width, height, viewMatrix=view_matrix, projectionMatrix=projection_matrix,
        renderer=bc.ER_BULLET_HARDWARE_OPENGL if renderer == "egl" else bc.ER_TINY_RENDERER,
        shadow=0, lightDirection=list(light_direction), flags=flags)
    rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()
    depth = np.reshape(np.asarray(depth, dtype=np.float32), (height, width))
    seg = np.reshape(np.asarray(seg, dtype=np.int32), (height, width)) if segmentation else None
    return rgb, depth, seg


def render_frame(bc, camera: CameraModel = NOMINAL_CAMERA,
                 appearance: Appearance = NOMINAL_APPEARANCE, frame_index: int = 0,
                 segmentation: bool = False) -> Frame:
    """
    Render what ``camera`` sees in client ``bc`` under ``appearance`` (module docstring).

    The pixel and depth noise of frame ``frame_index`` come from ``appearance.seed`` and
    the index: the same scene, appearance and index give the same frame.
    """
    renderer = renderer_name(bc)
    view = camera.view_matrix(appearance.true_pose(camera))
    rgb, buffer, seg = capture(bc, camera.width, camera.height, view,
                               camera.projection_matrix(renderer), renderer, segmentation,
                               appearance.light_direction)
    depth = camera.depth_from_buffer(buffer)
    if appearance.preset != "none":
        rng = np.random.default_rng([appearance.seed, frame_index])
        image = rgb.astype(np.float32) * appearance.light_intensity
        if appearance.blur_sigma > 0:
            # scipy on first use: a world under the nominal look, and its start, go without
            from scipy.ndimage import gaussian_filter
            image = gaussian_filter(image, sigma=(appearance.blur_sigma,
                                                  appearance.blur_sigma, 0), truncate=3.0)
        image += rng.normal(0.0, appearance.noise_sigma, image.shape).astype(np.float32)
        rgb = np.clip(np.rint(image), 0, 255).astype(np.uint8)
        depth = (depth + rng.normal(0.0, appearance.depth_noise, depth.shape)
                 ).astype(np.float32)
    return Frame(rgb=rgb, depth=depth, segmentation=seg, renderer=renderer)
