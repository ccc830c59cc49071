"""
The robot's camera (pbd_sim.camera).

Intrinsics against rendered points, depth against the table, the CameraInfo fields, and the
seeded appearance presets in a real pybullet world.
"""
from __future__ import annotations

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient
import pytest

from pbd_sim import camera as cam
from pbd_sim import layout
from pbd_sim import matching_task as mt
from pbd_sim.world import TabletopWorld


@pytest.fixture()
def client():
    bc = BulletClient(connection_mode=p.DIRECT)
    yield bc
    bc.disconnect()


def marker(bc, xy, z=0.0, half=0.006):
    """Make a thin flat square (visual only) centered at (x, y, z) on the table."""
    vis = bc.createVisualShape(bc.GEOM_BOX, halfExtents=[half, half, 0.0002],
                               rgbaColor=[1, 0, 0, 1])
    return bc.createMultiBody(baseMass=0, baseVisualShapeIndex=vis,
                              basePosition=[xy[0], xy[1], z])


def test_the_camera_info_fields_are_the_intrinsics():
    c = cam.NOMINAL_CAMERA
    info = c.camera_info_fields()
    assert (info["width"], info["height"]) == (640, 480)
    assert info["k"] == [c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1]
    assert info["p"] == [c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0]
    assert info["d"] == [0.0] * 5 and info["distortion_model"] == "plumb_bob"
    assert info["r"] == [1, 0, 0, 0, 1, 0, 0, 0, 1]
    assert 450 <= c.fx == c.fy <= 600
    pose = c.pose()
    assert np.allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3))
    assert np.isclose(np.linalg.det(pose[:3, :3]), 1.0)
    # the model is frozen and keeps its pose as 16 numbers
    with pytest.raises(AttributeError):
        c.fx = 1.0
    assert len(c.table_from_camera) == 16


def test_every_block_home_and_place_lies_inside_the_nominal_image():
    c, g = cam.NOMINAL_CAMERA, layout.NOMINAL
    lay = layout.Layout()
    corners = []
    for x, y in lay.place_centers:
        a, b = g.half_extents("2")
        corners += [(x + sx * a, y + sy * b, 0.0) for sx in (-1, 1) for sy in (-1, 1)]
    for x, y in lay.block_homes:
        e = g.edge("2") / 2
        corners += [(x + sx * e, y + sy * e, 2 * e) for sx in (-1, 1) for sy in (-1, 1)]
    uv = c.project(corners)
    margin = 15
    assert (uv[:, 0] > margin).all() and (uv[:, 0] < c.width - margin).all(), uv
    assert (uv[:, 1] > margin).all() and (uv[:, 1] < c.height - margin).all(), uv
    # blocks on the left, far side of the table (+x) at the top
    assert c.project([(0.62, 0.17, 0)])[0, 0] < c.project([(0.57, -0.12, 0)])[0, 0]
    assert c.project([(0.62, 0.17, 0)])[0, 1] < c.project([(0.30, 0.17, 0)])[0, 1]


def predicted_mask(c, xy, half, shape):
    """Pixels whose centers see the marker at ``xy`` (an axis-aligned box in the image)."""
    x, y = xy
    uv = c.project([(x + sx * half, y + sy * half, 0.0) for sx in (-1, 1) for sy in (-1, 1)])
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]]
    return ((cols >= uv[:, 0].min()) & (cols <= uv[:, 0].max())
            & (rows >= uv[:, 1].min()) & (rows <= uv[:, 1].max()))


@pytest.mark.parametrize("renderer", ["tiny", "egl"])
def test_a_rendered_point_lands_on_its_projected_pixel(client, renderer):
    """
    The half-pixel convention: markers cover the pixels whose centers K projects into them.

    Thirty small squares at random spots; the pixels each covers are predicted from K and
    from K with its principal point moved by a quarter and a half pixel either way: K's
    own prediction misses fewest pixels, and half a pixel off misses at least twice as many
    (the other common convention, and TinyRenderer's own before PIXEL_SHIFT).
    """
    # before any body (EGL draws only later ones)
    assert cam.renderer_name(client, renderer) == renderer
    # an off-center principal point and unequal focal lengths, so each term counts
    c = cam.CameraModel(fx=520.0, fy=540.0, cx=301.25, cy=252.75)
    rng = np.random.default_rng(0)
    points = list(zip(rng.uniform(0.28, 0.62, 30), rng.uniform(-0.33, 0.15, 30)))
    half = 0.006
    bodies = [marker(client, xy, half=half) for xy in points]
    frame = cam.render_frame(client, c, segmentation=True)
    assert frame.renderer == renderer
    shape = frame.segmentation.shape

    def missed(dx, dy):
        k = cam.CameraModel(fx=520.0, fy=540.0, cx=301.25 + dx, cy=252.75 + dy)
        return sum(int(((frame.segmentation == body)
                        != predicted_mask(k, xy, half, shape)).sum())
                   for body, xy in zip(bodies, points))

    right = missed(0, 0)
    for d in (0.25, -0.25, 0.5, -0.5):
        assert missed(d, 0) > right and missed(0, d) > right, d
    for d in (0.5, -0.5):
        assert min(missed(d, 0), missed(0, d)) >= 2 * right, d


def test_the_depth_image_reads_the_table_and_a_plate_in_metres(client):
    """Looking straight down, the optical z of the table top is the camera's height."""
    c = cam.NOMINAL_CAMERA
    from pbd_sim import bodies
    cam.renderer_name(client)
    bodies.create_table(client)
    plate = marker(client, (0.455, -0.09), z=0.05, half=0.03)
    frame = cam.render_frame(client, c, segmentation=True)
    height = c.pose()[2, 3]
    table = frame.segmentation == 0
    assert table.sum() > 0.8 * c.width * c.height
    assert np.abs(frame.depth[table] - height).max() < 2e-4
    on_plate = frame.segmentation == plate
    assert np.abs(frame.depth[on_plate] - (height - 0.0502)).max() < 2e-4
    assert frame.depth.dtype == np.float32 and frame.rgb.dtype == np.uint8
    # the conversion against its closed form at the two ends of the buffer
    assert np.allclose(c.depth_from_buffer([0.0, 1.0]), [c.near, c.far])


def test_appearance_is_seeded_and_stays_within_the_stated_calibration_error():
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(3))
    for preset in cam.CAMERA_NOISE:
        a = cam.sample_appearance(preset, scene, np.random.default_rng(7))
        assert a == cam.sample_appearance(preset, scene, np.random.default_rng(7))
        assert a != cam.sample_appearance(preset, scene, np.random.default_rng(8))
        mm, deg = cam.CALIBRATION_ERROR[preset]
        assert np.abs(a.pose_error_mm).max() <= mm and np.abs(a.pose_error_deg).max() <= deg
        ids = [o.id for o in scene.blocks + scene.places]
        shades = {a.shade(i) for i in ids}
        assert len(shades) == (1 if preset == "none" else len(ids))
    hard = cam.sample_appearance("hard", scene, np.random.default_rng(7))
    real = cam.sample_appearance("realistic", scene, np.random.default_rng(7))
    assert hard.geometry == layout.NEAR_SIZES and real.geometry == layout.NOMINAL
    assert hard.light_intensity < real.light_intensity
    with pytest.raises(ValueError, match="camera_noise"):
        cam.sample_appearance("blurry", scene, np.random.default_rng(0))


def test_world_frames_are_seeded_noisy_and_use_the_preset_geometry():
    """Frames repeat exactly (with TinyRenderer, the world's default)."""
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(5))
    with TabletopWorld(camera_noise="realistic") as world:
        world.load_scene(scene)
        first, second = world.camera_frame(), world.camera_frame()
        assert not np.array_equal(first.rgb, second.rgb)      # fresh noise each frame
        world.load_scene(scene)
        again = world.camera_frame()
        assert np.array_equal(first.rgb, again.rgb) and np.array_equal(first.depth, again.depth)
        assert first.renderer == cam.renderer_name(world.bc) == world.renderer == "tiny"
        # no two objects share a color: each body's rim color is its own
        colors = {tuple(np.round(world.bc.getVisualShapeData(body)[1][7], 6))
                  for _, body in world.pieces()}
        assert len(colors) == 9
        world.load_scene(scene, camera_noise="hard")
        block = scene.blocks[0]
        (lo, hi) = world.bc.getAABB(world.pieces()[0][1])
        assert np.isclose(hi[2] - lo[2], layout.NEAR_SIZES.edge(block.attributes["size"]),
                          atol=2e-3)
        world.load_scene(scene, camera_noise="none")
        nominal = {tuple(np.round(world.bc.getVisualShapeData(body)[1][7], 6))
                   for _, body in world.pieces()}
        assert len(nominal) <= 2                              # red and green rims only
        with pytest.raises(ValueError, match="camera_noise"):
            world.load_scene(scene, camera_noise="loud")


def test_the_renderer_is_chosen_once_per_client(client):
    assert cam.renderer_name(client, "auto") in cam.RENDERERS
    chosen = cam.renderer_name(client)
    assert cam.renderer_name(client, "auto") == chosen
    other = "tiny" if chosen == "egl" else "egl"
    with pytest.raises(ValueError, match="renders with"):
        cam.renderer_name(client, other)
    with pytest.raises(ValueError, match="renderer must be one of"):
        cam.renderer_name(client, "opengl")
