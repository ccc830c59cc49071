"""
The executor's ``source:=camera`` core (pbd_sim.seen_execution) and the world's picks at poses.

Plain Python, no DDS. Hand-worked frames (the helpers of test_seen_demonstration: objects
made by hand where the layout puts them) for planning from detections and for the flags of
believed against true placements; the real pybullet world for a pick at a pose where no
block is, or over another block; and the benchmark's command on one scene.
"""
from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.layout import DROP_GAP
from pbd_sim.perception.seen_demonstration import sensor_readings
from pbd_sim.seen_execution import believed_placements, look, plan_from_view
from pbd_sim.world import TabletopWorld
from test_seen_demonstration import calibration, home_frame, LAYOUT, scene, seen, slot

REPO = Path(__file__).resolve().parents[2]
RULE = mt.PAPER_TASK


def rule_score(block, place) -> float:
    return float(RULE.matches(block, place))


def flipped(obj: mt.SceneObject, attribute: str) -> mt.SceneObject:
    """Return the object with ``attribute`` read as its other value (a misreading)."""
    values = mt.BLOCK_VALUES[attribute]
    other = values[1 - values.index(obj.attributes[attribute])]
    return mt.SceneObject(obj.id, obj.kind, {**obj.attributes, attribute: other})


def test_plan_from_detections_follows_the_rule_on_what_is_read_and_picks_where_seen():
    s = scene()
    cal = calibration()
    frame = home_frame(s, where={s.blocks[1].id: (0.545, 0.168)})   # 5 mm off its home
    identities, view = look(frame, sensor_readings(s), cal)
    plan, moves = plan_from_view(view, sensor_readings(s), rule_score)
    assert [d.block_id for d in plan] == [b.id for b in s.blocks]
    assert {d.block_id: d.place_id for d in plan} == mt.demonstrate(s, RULE)
    # f1..f10 came from the sensors, the looks from the camera: together the true scene
    assert view.scene == s
    per_place: dict[str, int] = {}
    for b, d in zip(s.blocks, plan):
        m = moves[b.id]
        x, y, z = dict(frame)[f"block-{s.blocks.index(b) + 1}"].position
        assert m.pick == (x, y, z)
        j = [q.id for q in s.places].index(d.place_id)
        k = per_place.setdefault(d.place_id, 0)
        per_place[d.place_id] += 1
        assert m.release[:2] == pytest.approx(slot(j, k))
        assert m.release[2] == pytest.approx(0.0064 + z + DROP_GAP)
    assert moves[s.blocks[1].id].pick[:2] == (0.545, 0.168)


def test_a_misread_block_is_planned_by_its_reading_and_an_unseen_one_stays():
    s = scene()
    cal = calibration()
    frame = home_frame(s)
    misread = flipped(s.blocks[0], "background_color")
    frame[0] = (frame[0][0], seen(misread, LAYOUT.block_homes[0]))
    del frame[2]                                               # block 2 is not seen
    _, view = look(frame, sensor_readings(s), cal)
    plan, moves = plan_from_view(view, sensor_readings(s), rule_score)
    as_read = mt.Scene(s.scene_id, s.seed, (misread,) + s.blocks[1:], s.places)
    wanted = mt.demonstrate(as_read, RULE)
    assert plan[0].place_id == wanted[s.blocks[0].id] != mt.demonstrate(s, RULE)[s.blocks[0].id]
    assert plan[2].place_id is None and "does not see" in plan[2].reason
    assert s.blocks[2].id not in moves and len(moves) == 4
    assert any("never seen" in line for line in view.status)


def test_believed_placements_agree_with_the_world_or_are_flagged():
    s = scene()
    cal = calibration()
    identities, _ = look(home_frame(s), sensor_readings(s), cal)
    truth = mt.demonstrate(s, RULE)
    b0, b1, b2 = (b.id for b in s.blocks[:3])
    places = [q.id for q in s.places]
    where = {b: slot(places.index(q), 0) for b, q in truth.items()}
    wrong = places[(places.index(truth[b1]) + 1) % 4]          # the camera sees b1 elsewhere
    where[b1] = slot(places.index(wrong), 1)
    after = [(t, o) for t, o in home_frame(s, where=where) if t != "block-3"]   # b2 lost
    beliefs = {b.block_id: b for b in believed_placements(identities, after, cal, truth)}
    assert beliefs[b0].believed_place == truth[b0] and beliefs[b0].disagreement == ""
    assert beliefs[b0].believed_position[:2] == pytest.approx(where[b0])
    assert beliefs[b1].believed_place == wrong
    assert beliefs[b1].disagreement == (f"the camera sees {b1} on {wrong}, the world on "
                                        f"{truth[b1]}")
    assert beliefs[b2].believed_position is None
    assert beliefs[b2].disagreement == (f"the camera does not see {b2}; the world has it "
                                        f"on {truth[b2]}")
    assert sum(bool(b.disagreement) for b in beliefs.values()) == 2


@pytest.fixture(scope="module")
def world():
    with TabletopWorld() as w:
        yield w


def test_a_pick_where_no_block_is_fails_and_moves_nothing(world):
    s = mt.scene_from_seed(RULE, 11)
    world.load_scene(s)
    block, place = s.blocks[0].id, s.places[0].id
    before = world.final_poses()
    empty = (0.46, 0.0, 0.034)                         # between the blocks and the places
    r = world.place_block(block, place, "robot", True,
                          poses=(empty, tuple(slot(0, 0)) + (0.04,)))
    assert not r.success and r.block_id == block and r.message.startswith("grasp: suction")
    after = world.final_poses()
    assert all(np.allclose(before[b][0], after[b][0], atol=1e-3) for b in before)
    assert world.final_places() == {b.id: None for b in s.blocks}


def test_a_pick_over_another_block_grasps_that_one_and_says_so(world):
    s = mt.scene_from_seed(RULE, 12)
    world.load_scene(s)
    meant, other, place = s.blocks[0].id, s.blocks[1].id, s.places[2].id
    (x, y, z), _ = world.block_pose(other)
    top = z + world.geometry.edge(s.blocks[1].attributes["size"]) / 2
    r = world.place_block(meant, place, "robot", True,
                          poses=((x, y, top), tuple(slot(2, 0)) + (0.045,)))
    assert not r.success and r.block_id == other
    assert f"grasped {other}" in r.message and f"{meant} was not moved" in r.message
    assert world.location_of(other) == place and world.location_of(meant) is None
    with pytest.raises(ValueError, match="need the arm"):
        world.place_block(meant, place, poses=((x, y, top), (x, y, top)))


def test_the_benchmark_command_runs_on_one_scene(tmp_path):
    """The command of benchmarks/bench_picks.py, on one scene (5 picks)."""
    subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_picks.py"), "--picks",
                    "5", "--out", str(tmp_path)], check=True, timeout=300,
                   capture_output=True)
    result = json.loads((tmp_path / "picks.json").read_text())
    assert result["perceived"]["picks"] == result["true"]["picks"] == 5
    assert result["true"]["success"] == 5
    assert (tmp_path / "picks.png").stat().st_size > 0
    assert "| perceived" in (tmp_path / "picks.md").read_text()


def test_the_world_node_takes_finite_poses_only():
    """A PickPlace goal's poses reach the world as points; one not finite is refused."""
    from pbd_msgs.action import PickPlace
    from pbd_sim.nodes.world_node import move_poses

    goal = PickPlace.Goal(block_id="block_0", place_id="place_0")
    assert move_poses(goal) is None
    goal.at_poses = True
    goal.pick_pose.position.x, goal.pick_pose.position.z = 0.5, 0.03
    goal.place_pose.position.y = -0.1
    assert move_poses(goal) == ((0.5, 0.0, 0.03), (0.0, -0.1, 0.0))
    goal.place_pose.position.y = float("nan")
    with pytest.raises(ValueError, match="not finite"):
        move_poses(goal)
