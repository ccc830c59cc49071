"""
Demonstrations as the camera saw them (pbd_sim.perception.seen_demonstration), plain Python.

Hand-worked frames (objects made by hand where the layout puts them) for each rule of the
module: the join by slot, a moved block found again by its look, a restarted perception
node, look-alike blocks, a block on no place, on two or lost, a place never seen. Then
frames the real pybullet world renders, against the world's truth.
"""
from __future__ import annotations

import numpy as np
import pytest

from pbd_sim import camera as cam
from pbd_sim import matching_task as mt
from pbd_sim.layout import Layout
from pbd_sim.perception import Calibration, perceive, SeenObject
from pbd_sim.perception.scores import SEEN_ATTRIBUTES, VALUES
from pbd_sim.perception.seen_demonstration import (PERCEIVED_FEATURES, SceneIdentities,
                                                   seen_demonstration, SENSED_ATTRIBUTES,
                                                   sensor_readings, track)
from pbd_sim.world import TabletopWorld

LAYOUT = Layout()
CAMERA = cam.NOMINAL_CAMERA


def calibration() -> Calibration:
    info = CAMERA.camera_info_fields()
    return Calibration.from_camera_info(info["k"], info["width"], info["height"], CAMERA.pose())


def seen(obj: mt.SceneObject, xy, score=0.97, half=(0.09, 0.065)) -> SeenObject:
    """Return what a sure camera reports of ``obj`` at table ``xy``, each reading at ``score``."""
    z = 0.0064 if obj.kind == "place" else 0.034
    hyp = {}
    for a in SEEN_ATTRIBUTES:
        first, second = VALUES[obj.kind][a]
        p = score if obj.attributes[a] == second else 1 - score
        hyp[a] = {first: 1 - p, second: p}
    if obj.kind == "place":
        corners = [(xy[0] + sx * half[0], xy[1] + sy * half[1], z)
                   for sx in (-1, 1) for sy in (-1, 1)]
    else:
        corners = [(xy[0] + sx * 0.013, xy[1] + sy * 0.013, z) for sx in (-1, 1)
                   for sy in (-1, 1)]
    uv = CAMERA.project(corners)
    (u0, v0), (u1, v1) = uv.min(axis=0), uv.max(axis=0)
    return SeenObject(obj.kind, ((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0, v1 - v0),
                      (float(xy[0]), float(xy[1]), z), hyp)


def scene(seed=5):
    return mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(seed))


def home_frame(s: mt.Scene, where=None, ids=None):
    """Every object in its layout slot, or at ``where[id]``; tracking ids ``ids[id]``."""
    where, ids = where or {}, ids or {}
    out = []
    for i, b in enumerate(s.blocks):
        xy = where.get(b.id, LAYOUT.block_homes[i])
        out.append((ids.get(b.id, f"block-{i + 1}"), seen(b, xy)))
    for j, q in enumerate(s.places):
        xy = where.get(q.id, LAYOUT.place_centers[j])
        out.append((ids.get(q.id, f"place-{j + 1}"), seen(q, xy)))
    return out


def slot(place_index: int, k: int):
    return tuple(LAYOUT.slots(place_index)[k])


def test_sensors_carry_ids_order_and_f1_to_f10_only():
    s = scene()
    sensors = sensor_readings(s)
    assert [oid for oid, _ in sensors.blocks] == [b.id for b in s.blocks]
    assert [oid for oid, _ in sensors.places] == [q.id for q in s.places]
    assert SENSED_ATTRIBUTES == tuple(f"f{i}" for i in range(1, 11))
    for (oid, values), obj in zip(sensors.blocks + sensors.places, s.blocks + s.places):
        assert values == {a: obj.attributes[a] for a in SENSED_ATTRIBUTES}
    assert len(PERCEIVED_FEATURES) == 10
    assert all(f.split(".")[1] in SEEN_ATTRIBUTES for f in PERCEIVED_FEATURES)


def test_a_clean_demonstration_is_the_truths_record_with_scores():
    s = scene()
    moves = mt.demonstrate(s, mt.PAPER_TASK)
    index = {q.id: j for j, q in enumerate(s.places)}
    used = {}
    where = {}
    frames = [home_frame(s)]
    for i, b in enumerate(s.blocks):
        j = index[moves[b.id]]
        where[b.id] = slot(j, used.get(j, 0))
        used[j] = used.get(j, 0) + 1
        # the moved block comes back under a new tracking id, far from home
        frames.append(home_frame(s, where, ids={x: f"block-{10 + n}" for n, x in
                                                enumerate(where)}))
    demo = seen_demonstration(frames, sensor_readings(s), calibration())
    assert demo.complete and demo.status == ()
    assert demo.assignment == moves
    assert demo.scene == s
    record = demo.record()
    truth = mt.demonstration_record(s, mt.PAPER_TASK)
    assert {k: record[k] for k in truth} == truth
    assert record["scores"] == {o.id: {a: pytest.approx(0.97) for a in SEEN_ATTRIBUTES}
                                for o in s.blocks + s.places}
    assert record["perceived"] == list(PERCEIVED_FEATURES) and record["status"] == []


def test_readings_come_from_the_first_frame_that_shows_the_object():
    s = scene()
    first = home_frame(s)
    # later, the place p0 is read wrong and sure of it (a block covers its decal)
    wrong = mt.SceneObject("p0", "place", {**s.places[0].attributes, "inside_shape":
                                           "ellipse" if s.places[0].attributes["inside_shape"]
                                           == "rectangle" else "rectangle"})
    later = [(t, seen(wrong, o.position[:2], score=0.999) if t == "place-1" else o)
             for t, o in home_frame(s, {"b0": slot(0, 0)})]
    demo = seen_demonstration([first, later], sensor_readings(s), calibration())
    assert demo.scene.place("p0").attributes == s.places[0].attributes
    assert demo.scores["p0"]["inside_shape"] == pytest.approx(0.97)


def test_a_restarted_perception_node_numbers_anew_and_nothing_is_swapped():
    s = scene()
    frames = [home_frame(s), home_frame(s, {"b0": slot(1, 0)}, ids={"b0": "block-9"})]
    # the new node's ids run backwards over the old ones (block-1 is now another block)
    n = len(s.blocks)
    renamed = {b.id: f"block-{n - i}" for i, b in enumerate(s.blocks)}
    frames.append(home_frame(s, {"b0": slot(1, 0), "b1": slot(2, 0)}, ids=renamed))
    follow = SceneIdentities(sensor_readings(s))
    for frame in frames:
        follow.update(frame)
    demo = follow.demonstration(calibration())
    assert demo.assignment == {"b0": s.places[1].id, "b1": s.places[2].id}
    assert demo.scene.blocks == s.blocks
    assert [line for line in demo.status if "alike" in line or "swapped" in line] == []
    # the three blocks still at home are on no place: said so, not dropped
    assert sorted(line.split()[0] for line in demo.status) == ["b2", "b3", "b4"]
    assert all("on no place" in line for line in demo.status)
    assert not demo.complete


def twins():
    """Return a scene whose blocks b0 and b1 look the same (their f1..f10 differ)."""
    s = scene()
    b0, b1 = s.blocks[0], s.blocks[1]
    same = {**b1.attributes, **{a: b0.attributes[a] for a in SEEN_ATTRIBUTES},
            "f1": "1" if b0.attributes["f1"] == "0" else "0"}
    blocks = (b0, mt.SceneObject("b1", "block", same)) + s.blocks[2:]
    return mt.Scene(s.scene_id, s.seed, blocks, s.places)


def test_look_alike_blocks_moved_in_one_step_are_reported():
    s = twins()
    frames = [home_frame(s), home_frame(s, {"b0": slot(0, 0), "b1": slot(1, 0)},
                                        ids={"b0": "block-7", "b1": "block-8"})]
    demo = seen_demonstration(frames, sensor_readings(s), calibration())
    assert any("b0" in line and "b1" in line and "swapped" in line for line in demo.status)


def test_look_alike_blocks_moved_one_at_a_time_are_told_apart():
    s = twins()
    frames = [home_frame(s), home_frame(s, {"b0": slot(0, 0)}, ids={"b0": "block-7"}),
              home_frame(s, {"b0": slot(0, 0), "b1": slot(1, 0)},
                         ids={"b0": "block-7", "b1": "block-8"})]
    demo = seen_demonstration(frames, sensor_readings(s), calibration())
    assert demo.assignment == {"b0": s.places[0].id, "b1": s.places[1].id}
    assert demo.scene.block("b1").attributes["f1"] == s.blocks[1].attributes["f1"]
    assert not any("swapped" in line for line in demo.status)


def test_a_block_lost_on_two_places_or_a_place_unseen_is_in_the_status():
    s = scene()
    where = {b.id: slot(k % 4, k // 4) for k, b in enumerate(s.blocks)}
    last = [(t, o) for t, o in home_frame(s, where) if t != "block-3"]   # b2: not seen
    demo = seen_demonstration([home_frame(s), last], sensor_readings(s), calibration())
    assert "b2 is not in the last frame: the camera lost it" in demo.status
    assert "b2" not in demo.assignment and not demo.complete
    assert set(demo.record()["blocks"]) == {b.id for b in s.blocks} - {"b2"}

    # two places seen overlapping (a misread extent): a block between them is on both
    wide = [(t, seen(o_obj, o.position[:2], half=(0.2, 0.2)) if t.startswith("place") else o)
            for (t, o), o_obj in zip(home_frame(s), s.blocks + s.places)]
    between = [(t, o) if t != "block-1" else
               (t, seen(s.blocks[0], (0.57, -0.205))) for t, o in wide]
    demo = seen_demonstration([wide, between], sensor_readings(s), calibration())
    assert any(line.startswith("b0 is on 2 places at once") for line in demo.status)

    no_place = [(t, o) for t, o in home_frame(s) if t != "place-2"]
    demo = seen_demonstration([no_place], sensor_readings(s), calibration())
    assert "p1 was never seen by the camera" in demo.status
    assert [q.id for q in demo.scene.places] == ["p0", "p2", "p3"]


def test_an_unknown_object_in_the_last_frame_is_reported():
    s = scene()
    stray = mt.SceneObject("x", "block", s.blocks[0].attributes)
    last = home_frame(s) + [("block-99", seen(stray, (0.45, 0.0)))]
    demo = seen_demonstration([home_frame(s), last], sensor_readings(s), calibration())
    assert any(line.startswith("a block seen at (0.450, 0.000) m") for line in demo.status)


@pytest.mark.parametrize("preset,seed", [("none", 3), ("realistic", 4)])
def test_rendered_demonstrations_read_as_the_world_has_them(preset, seed):
    """The real world renders a demonstration frame by frame; the camera's reading is its truth."""
    s = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(seed))
    moves = mt.demonstrate(s, mt.PAPER_TASK)
    with TabletopWorld(camera_noise=preset, renderer="tiny") as world:
        world.load_scene(s)
        frames = [world.camera_frame()]
        for block_id, place_id in moves.items():
            assert world.place_block(block_id, place_id).success
            frames.append(world.camera_frame())
        placed = {b: q for b, (q, _) in world.placed().items()}
    cal = calibration()
    tracked = track([perceive(f.rgb, f.depth, cal) for f in frames])
    demo = seen_demonstration(tracked, sensor_readings(s), cal)
    assert demo.status == () and demo.complete
    assert demo.assignment == placed == moves
    assert demo.scene == s
    truth = mt.demonstration_record(s, mt.PAPER_TASK)
    assert {k: demo.record()[k] for k in truth} == truth
    assert all(0.5 < p <= 1 for scores in demo.scores.values() for p in scores.values())
