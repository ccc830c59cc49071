"""The pybullet world on real physics (DIRECT): scenes, demonstrations, failures, determinism."""
import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.demonstration import perform_demonstration
from pbd_sim.instructors import DeliberateInstructor, RandomInstructor
from pbd_sim.layout import Layout
from pbd_sim.world import TabletopWorld

from sim_reference import ref_assignment

GEOM_BOX, GEOM_MESH = 3, 5       # pybullet geometry type codes (pybullet.GEOM_*)


@pytest.fixture
def world():
    w = TabletopWorld()
    yield w
    w.close()


def color_name(rgba):
    r, g, b = rgba[:3]
    if r > 0.6 and g < 0.3:
        return "red"
    if g > 0.5 and r < 0.3:
        return "green"
    return "other"


def test_layout_is_within_reach_and_slots_lie_on_the_smallest_place():
    lay = Layout()
    pts = list(lay.block_homes) + [tuple(s) for i in range(4) for s in lay.slots(i)]
    assert max(np.hypot(x, y) for x, y in pts) < 0.72
    # slot centers inside the smallest (size 1) ellipse, by the ellipse equation
    from pbd_sim.layout import PLACE_HALF_EXTENTS
    a, b = PLACE_HALF_EXTENTS["1"]
    for i in range(4):
        cx, cy = lay.place_centers[i]
        for x, y in lay.slots(i):
            assert ((x - cx) / a) ** 2 + ((y - cy) / b) ** 2 < 1


@pytest.mark.parametrize("seed", range(6))
def test_loaded_scene_shows_every_attribute_and_has_one_match_per_block(world, seed):
    rule = mt.TASKS[f"task{seed % 5 + 1}"]
    scene = mt.sample_scene(rule, np.random.default_rng(seed))
    world.load_scene(scene)
    ref_assignment(scene, rule)  # exactly one matching place per block
    bc = world.bc
    for obj, bodies in [(b, world._blocks) for b in scene.blocks] + \
                       [(q, world._places) for q in scene.places]:
        vis = {v[1]: v for v in bc.getVisualShapeData(bodies[obj.id])}
        a = obj.attributes
        assert color_name(vis[-1][7]) == a["background_color"]     # body
        assert color_name(vis[0][7]) == a["bounding_color"]        # rim
        round_out = a["outside_shape"] in ("cylinder", "ellipse")
        round_in = a["inside_shape"] in ("cylinder", "ellipse")
        assert vis[-1][2] == (GEOM_MESH if round_out else GEOM_BOX)
        assert vis[3][2] == (GEOM_MESH if round_in else GEOM_BOX)  # decal
        lo, hi = map(np.array, bc.getAABB(bodies[obj.id]))
        width = (hi - lo)[1]
        if obj.kind == "block":
            assert width == pytest.approx({"1": 0.026, "2": 0.036}[a["size"]], abs=2e-3)
        else:
            assert width == pytest.approx({"1": 0.130, "2": 0.156}[a["size"]], abs=3e-3)
    assert all(world.location_of(b.id) is None for b in scene.blocks)  # all start at home


@pytest.mark.parametrize("use_arm", [False, True])
def test_demonstration_puts_every_block_in_its_matching_place(world, use_arm):
    events = []
    world.add_listener(events.append)
    for seed, name in [(1, "task1"), (2, "task5")]:
        rule = mt.TASKS[name]
        scene = DeliberateInstructor(rule, np.random.default_rng(seed)).next_scene()
        world.load_scene(scene)
        events.clear()
        results = perform_demonstration(world, rule, use_arm=use_arm)
        assert all(r.success for r in results), [r.message for r in results]
        assert world.final_places() == ref_assignment(scene, rule)   # read from physics
        assert [(e.block_id, e.place_id, e.placed_by) for e in events] == \
               [(b.id, ref_assignment(scene, rule)[b.id], "instructor") for b in scene.blocks]
        for b in scene.blocks:  # upright and resting on the plate
            (x, y, z), q = world.block_pose(b.id)
            assert z == pytest.approx(0.004 + {"1": 0.013, "2": 0.018}[b.attributes["size"]],
                                      abs=2e-3)
            assert abs(q[0]) < 0.05 and abs(q[1]) < 0.05


def test_two_runs_with_the_same_seed_end_in_identical_poses():
    poses = []
    for _ in range(2):
        with TabletopWorld() as w:
            scene = RandomInstructor(mt.PAPER_TASK, np.random.default_rng(21)).next_scene()
            w.load_scene(scene)
            perform_demonstration(w, mt.PAPER_TASK, use_arm=True)
            poses.append(w.final_poses())
    assert poses[0] == poses[1]  # bit-identical


def test_unreachable_target_is_a_failed_move_with_a_reason():
    far = Layout(place_centers=((1.60, -0.10), (0.57, -0.29), (0.34, -0.12), (0.34, -0.29)))
    with TabletopWorld(layout=far) as w:
        scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0))
        w.load_scene(scene)
        home = w.block_pose("b0")[0]
        r = w.place_block("b0", "p0", placed_by="robot", use_arm=True)
        assert not r.success
        assert "unreachable" in r.message and "carry" in r.message
        assert w.location_of("b0") is None
        assert np.allclose(w.block_pose("b0")[0][:2], home[:2], atol=0.01)  # put back
        ok = w.place_block("b0", "p1", placed_by="robot", use_arm=True)   # arm still works
        assert ok.success, ok.message


def test_full_place_and_off_place_drops_are_reported(world):
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0))
    with TabletopWorld(layout=Layout(n_slots=2)) as w:
        w.load_scene(scene)
        rs = [w.place_block(b, "p0") for b in ("b0", "b1", "b2")]
        assert [r.success for r in rs] == [True, True, False]
        assert "full" in rs[2].message and rs[2].slot is None
    with TabletopWorld(layout=Layout(slot_ring=(0.0, 0.11))) as w:  # slot 0 beyond the place
        w.load_scene(scene)
        r = w.place_block("b0", "p0")
        assert not r.success and "not on p0" in r.message
        assert w.location_of("b0") != "p0"


def test_bad_requests_raise_clearly(world):
    with pytest.raises(RuntimeError, match="no scene"):
        world.final_places()
    world.load_scene(mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0)))
    with pytest.raises(KeyError, match="no block"):
        world.place_block("b9", "p0")
    with pytest.raises(KeyError, match="no place"):
        world.place_block("b0", "p9")
    with pytest.raises(ValueError, match="placed_by"):
        world.place_block("b0", "p0", placed_by="someone")
    six = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0), n_blocks=6)
    with pytest.raises(ValueError, match="block homes"):
        world.load_scene(six)


def test_pure_modules_import_neither_rclpy_nor_pybullet_needlessly():
    import subprocess
    import sys
    code = ("import sys, pbd_sim.matching_task, pbd_sim.layout, pbd_sim.execution;"
            "assert 'pybullet' not in sys.modules and 'rclpy' not in sys.modules;"
            "import pbd_sim.world, pbd_sim.render, pbd_sim.commands.render;"
            "assert 'rclpy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("use_arm", [True, False])
def test_a_move_reports_its_phases_and_stops_only_before_the_grasp(world, use_arm):
    """
    Phases in order; False at "grasp" leaves the block untouched and tells no listener.

    False at any later phase is not a safe point: the block is still placed.
    """
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(3))
    world.load_scene(scene)
    heard = []
    world.add_listener(heard.append)
    block, place = scene.blocks[0].id, scene.places[0].id
    before = world.block_pose(block)

    phases = []
    stopped = world.place_block(block, place, "robot", use_arm,
                                progress=lambda ph: phases.append(ph) or ph != "grasp")
    assert phases == ["approach", "grasp"]
    assert stopped.canceled and not stopped.success and "was not moved" in stopped.message
    assert np.allclose(world.block_pose(block)[0], before[0], atol=1e-4) and not heard
    assert world.location_of(block) is None and not world.arm.holding

    phases = []
    placed = world.place_block(block, place, "robot", use_arm,
                               progress=lambda ph: phases.append(ph) or ph == "grasp")
    assert phases == ["approach", "grasp", "carry", "release"]
    assert placed.success and not placed.canceled and world.location_of(block) == place
    assert heard == [placed]


def test_speed_keeps_the_physics_to_a_multiple_of_real_time():
    import time

    with pytest.raises(ValueError, match="speed must be"):
        TabletopWorld(speed=-1.0)
    with TabletopWorld(speed=4.0) as w:
        start = time.monotonic()
        for _ in range(240):          # one simulated second, at 4x real time
            w.bc.stepSimulation()
        assert time.monotonic() - start >= 0.25 - 0.01


@pytest.mark.parametrize("seed", range(4))
def test_a_drop_settles_early_where_the_full_settle_leaves_it(monkeypatch, seed):
    """A block stops being stepped once every block rests: the same rest as 60 steps give."""
    import pbd_sim.world as world_module

    def place_all(world):
        scene = mt.sample_scene(mt.TASKS["task1"], np.random.default_rng(seed))
        world.load_scene(scene)
        results = [world.place_block(b.id, scene.places[i % len(scene.places)].id)
                   for i, b in enumerate(scene.blocks)]
        return results, world.final_poses()

    with TabletopWorld() as world:
        early, early_poses = place_all(world)
    monkeypatch.setattr(world_module, "REST_STEPS", world_module.SETTLE_STEPS + 1)  # never
    with TabletopWorld() as world:
        full, full_poses = place_all(world)
    assert all(r.steps == world_module.SETTLE_STEPS for r in full)
    assert all(r.steps < world_module.SETTLE_STEPS for r in early), [r.steps for r in early]
    assert [(r.success, r.message) for r in early] == [(r.success, r.message) for r in full]
    for block, (position, orientation) in early_poses.items():
        reference, turned = full_poses[block]
        assert np.linalg.norm(np.subtract(position, reference)) < 1e-3, block   # 1 mm
        assert abs(abs(np.dot(orientation, turned)) - 1) < 1e-4, block           # ~1.6 degrees
