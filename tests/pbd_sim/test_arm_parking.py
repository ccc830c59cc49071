"""
The parked arm is out of the overhead pictures: the person judging sees every block.

Real pybullet (DIRECT). Two independent checks of one fact, for every overhead view of
:mod:`pbd_sim.render` (pitch below -80 degrees: ``"top"``, and any camera added beside
it), at the picture size the world node publishes:

- geometry: the 8 corners of every link's axis-aligned bounding box (pybullet's
  ``getAABB``), projected into the camera with the console's own mapping
  (:func:`pbd_sim.console.images.top_view_pixels`), span a pixel rectangle that does not
  meet the work area's: every block home and place footprint of the layout, at the
  table top and 4 cm above it;
- pixels: pybullet's segmentation buffer of that camera holds no pixel of the arm; the
  same for a frame of the world's camera (:meth:`TabletopWorld.camera_frame`).

Before, the arm stayed where its last move ended, 15 cm above the last place, and the
picture of an execution's end showed it over the places.
"""
import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.console.images import top_view_pixels
from pbd_sim.execution import execute, plan_execution
from pbd_sim.instructors import DeliberateInstructor
from pbd_sim.layout import BLOCK_EDGE, PLACE_HALF_EXTENTS
from pbd_sim.render import body_ids, VIEWS
from pbd_sim.world import TabletopWorld

WIDTH, HEIGHT = 640, 400     # the world node's default picture size
OVERHEAD = [name for name, cam in VIEWS.items() if cam.pitch < -80]


@pytest.fixture(scope="module")
def world():
    w = TabletopWorld()
    yield w
    w.close()


def pixel_box(points, view) -> tuple[float, float, float, float]:
    uv = top_view_pixels(np.asarray(points), WIDTH, HEIGHT, view)
    return uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()


def work_area(layout):
    """Corners of every block home and place footprint, at 0 and 4 cm above the table."""
    block = max(BLOCK_EDGE.values()) / 2
    ax, ay = np.max(list(PLACE_HALF_EXTENTS.values()), axis=0)
    xy = ([(x + dx, y + dy) for x, y in layout.block_homes
           for dx in (-block, block) for dy in (-block, block)]
          + [(x + dx, y + dy) for x, y in layout.place_centers
             for dx in (-ax, ax) for dy in (-ay, ay)])
    return [(x, y, z) for x, y in xy for z in (0.0, 0.04)]


def arm_over_table(world, view) -> list[int]:
    """Return the arm's links whose projected bounding box meets the work area's."""
    u0, v0, u1, v1 = pixel_box(work_area(world.layout), view)
    body, links = world.arm.body, range(-1, world.bc.getNumJoints(world.arm.body))
    over = []
    for link in links:
        lo, hi = (np.array(c) for c in world.bc.getAABB(body, link))
        corners = [[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                   for i in (0, 1) for j in (0, 1) for k in (0, 1)]
        a0, b0, a1, b1 = pixel_box(corners, view)
        if a0 < u1 and u0 < a1 and b0 < v1 and v0 < b1:
            over.append(link)
    return over


def arm_pixels(world, view) -> int:
    return int((body_ids(world.bc, view, WIDTH, HEIGHT) == world.arm.body).sum())


def arm_pixels_in_camera(world) -> int:
    """Return the pixels of the arm in a frame of the world's camera (its segmentation)."""
    return int((world.camera_frame(segmentation=True).segmentation == world.arm.body).sum())


def test_there_is_an_overhead_camera():
    assert "top" in OVERHEAD


@pytest.mark.parametrize("view", OVERHEAD)
def test_a_loaded_scene_is_pictured_without_the_arm(world, view):
    world.load_scene(DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(3)).next_scene())
    assert world.arm.parked
    assert arm_over_table(world, view) == [] and arm_pixels(world, view) == 0


@pytest.mark.parametrize("view", OVERHEAD)
def test_the_picture_of_an_executions_end_shows_the_whole_table(world, view):
    rule = mt.PAPER_TASK
    scene = DeliberateInstructor(rule, np.random.default_rng(4)).next_scene()
    world.load_scene(scene)
    seen = []   # what a listener's picture of each move would show of the arm

    def picture(result):
        seen.append((result.block_id, arm_over_table(world, view), arm_pixels(world, view)))

    world.add_listener(picture)
    try:
        report = execute(world, plan_execution(scene, lambda b, q: float(rule.matches(b, q))))
    finally:
        world.remove_listener(picture)
    assert report.failures == []
    assert len(seen) == 5
    # The check sees the arm where it is over the table: after every move but the last...
    assert all(over and pixels > 0 for _, over, pixels in seen[:-1]), seen
    # ...and the last move parks it before it is reported.
    assert seen[-1][1:] == ([], 0), seen
    # A parked arm moves again: the next execution starts from there.
    world.load_scene(scene)
    again = execute(world, plan_execution(scene, lambda b, q: float(rule.matches(b, q))))
    assert again.failures == [] and again.final_places == report.final_places


def test_the_camera_sees_the_arm_over_the_table_and_not_once_parked(world):
    scene = DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(6)).next_scene()
    world.load_scene(scene)
    assert arm_pixels_in_camera(world) == 0
    b, q = next(iter(mt.demonstrate(scene, mt.PAPER_TASK).items()))
    assert world.place_block(b, q, placed_by="robot", use_arm=True).success
    assert arm_pixels_in_camera(world) > 0      # above the place it just dropped a block on
    world.park_arm()
    assert arm_pixels_in_camera(world) == 0


def test_parking_costs_less_than_half_of_one_blocks_move(world):
    scene = DeliberateInstructor(mt.PAPER_TASK, np.random.default_rng(5)).next_scene()
    world.load_scene(scene)
    b, q = next(iter(mt.demonstrate(scene, mt.PAPER_TASK).items()))
    move = world.place_block(b, q, placed_by="robot", use_arm=True)
    assert move.success and not world.arm.parked
    park = world.arm.park()
    assert park.success and world.arm.parked
    assert park.steps < move.steps / 2, (park.steps, move.steps)
    assert world.arm.park().steps == 0    # parked already: nothing moves
