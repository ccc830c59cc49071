"""
Perception (pbd_sim.perception) on frames the real pybullet world renders.

Scored against the world's truth; scores that are probabilities; the benchmark's command.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
import shlex
import subprocess
import sys

import numpy as np
import pytest

from pbd_sim import bodies
from pbd_sim import camera as cam
from pbd_sim import matching_task as mt
from pbd_sim.perception import Calibration, perceive, SEEN_ATTRIBUTES
from pbd_sim.world import TabletopWorld

REPO = Path(__file__).resolve().parents[2]
FRAME_FILE = Path(__file__).parent / "data" / "perception-frame.npz"
# the preset, seed and blocks placed of the recorded frame (PBD_REGENERATE=1 rewrites it)
RECORDED = ("none", 11, 3)


def calibration(camera=cam.NOMINAL_CAMERA) -> Calibration:
    info = camera.camera_info_fields()
    return Calibration.from_camera_info(info["k"], info["width"], info["height"],
                                        camera.pose())


def frame_and_truth(preset: str, seed: int, moves: int = 2, renderer: str = "tiny"):
    """Render a seeded scene with ``moves`` blocks placed by hand; return it and the truth."""
    scene = mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(seed))
    with TabletopWorld(camera_noise=preset, renderer=renderer) as world:
        world.load_scene(scene)
        for block, place in zip(scene.blocks[:moves], scene.places[1:moves + 1]):
            assert world.place_block(block.id, place.id).success
        frame = world.camera_frame()
        truth = []
        for obj, body in world.pieces():
            (x, y, z), _ = world.bc.getBasePositionAndOrientation(body)
            top = (z - bodies.rest_height(obj, world.geometry)
                   + bodies.top_height(obj, world.geometry))
            truth.append((obj, np.array([x, y, top])))
    return frame, truth


def nearest(seen, obj, where):
    same = [s for s in seen if s.kind == obj.kind]
    return min(same, key=lambda s: np.hypot(*(np.array(s.position[:2]) - where[:2])))


@pytest.mark.parametrize("preset,seed,renderer", [("none", 1, "tiny"), ("realistic", 2, "tiny"),
                                                  ("realistic", 3, "auto")])
def test_every_object_is_found_and_read_right(preset, seed, renderer):
    frame, truth = frame_and_truth(preset, seed, renderer=renderer)
    seen = perceive(frame.rgb, frame.depth, calibration())
    assert sorted(s.kind for s in seen) == sorted(o.kind for o, _ in truth)
    for obj, where in truth:
        s = nearest(seen, obj, where)
        assert np.hypot(*(np.array(s.position[:2]) - where[:2])) < 0.004, (obj.id, s.position)
        assert abs(s.position[2] - where[2]) < 0.004
        assert s.reading() == {a: obj.attributes[a] for a in SEEN_ATTRIBUTES}, obj.id
        for a in SEEN_ATTRIBUTES:
            scores = s.hypotheses[a]
            assert set(scores) == set((mt.BLOCK_VALUES if obj.kind == "block"
                                       else mt.PLACE_VALUES)[a])
            assert all(0 <= v <= 1 for v in scores.values())
            assert np.isclose(sum(scores.values()), 1.0)
    # the same frame gives the same detections, in the same order
    assert perceive(frame.rgb, frame.depth, calibration()) == seen


def test_hard_frames_are_found_and_their_wrong_readings_score_low():
    """Hard frames: every object found; most readings right; a wrong one is not sure."""
    right = wrong = 0
    for seed in (4, 5):
        frame, truth = frame_and_truth("hard", seed)
        seen = perceive(frame.rgb, frame.depth, calibration())
        assert len(seen) == len(truth)
        for obj, where in truth:
            s = nearest(seen, obj, where)
            assert np.hypot(*(np.array(s.position[:2]) - where[:2])) < 0.012
            for a in SEEN_ATTRIBUTES:
                value, score = s.best(a)
                if value == obj.attributes[a]:
                    right += 1
                else:
                    wrong += 1
                    assert score < 0.99, (obj.id, a, score)
    assert right >= 0.9 * (right + wrong)


def test_without_depth_the_table_plane_still_gives_kinds_places_and_place_colors():
    """
    Without depth the objects are found by color, on assumed heights.

    A block's sides then belong to its face, so only the places are read in full here.
    """
    frame, truth = frame_and_truth("none", 6, moves=0)
    seen = perceive(frame.rgb, None, calibration())
    assert sorted(s.kind for s in seen) == sorted(o.kind for o, _ in truth)
    for obj, where in truth:
        s = nearest(seen, obj, where)
        assert np.hypot(*(np.array(s.position[:2]) - where[:2])) < 0.02
        if obj.kind == "place":
            assert s.reading() == {a: obj.attributes[a] for a in SEEN_ATTRIBUTES}


def test_a_calibration_off_its_camera_reads_positions_off():
    """Perception uses the calibration it is given: a camera moved 1 cm reads 1 cm off."""
    frame, truth = frame_and_truth("none", 7, moves=0)
    moved = cam.NOMINAL_CAMERA.pose() @ cam.pose_matrix(np.eye(3), (0.01, 0.0, 0.0))
    seen = perceive(frame.rgb, frame.depth, Calibration(cam.NOMINAL_CAMERA.K(), 640, 480,
                                                        moved))
    obj, where = truth[0]
    s = nearest(seen, obj, where)
    offset = np.array(s.position[:2]) - where[:2]
    assert 0.008 < np.hypot(*offset) < 0.012


def test_the_recorded_frame_of_the_core_tests_is_what_the_world_renders():
    """tests/pbd_sim/data/perception-frame.npz (test_perception_core.py): a fresh render."""
    frame, truth = frame_and_truth(*RECORDED)
    fresh = {"rgb": frame.rgb, "depth": frame.depth, "k": cam.NOMINAL_CAMERA.K(),
             "pose": cam.NOMINAL_CAMERA.pose(),
             "truth": json.dumps([{"kind": o.kind, "attributes": o.attributes,
                                   "position": [round(float(v), 6) for v in where]}
                                  for o, where in truth])}
    if os.environ.get("PBD_REGENERATE"):
        np.savez_compressed(FRAME_FILE, **fresh)
    recorded = np.load(FRAME_FILE)
    assert np.array_equal(recorded["rgb"], fresh["rgb"])
    assert np.array_equal(recorded["depth"], fresh["depth"])
    assert str(recorded["truth"]) == fresh["truth"]


def test_the_benchmark_command_of_the_results_readme_runs(tmp_path):
    """The README's command, on 3 scenes into a scratch folder, writes every output."""
    readme = (REPO / "results" / "perception" / "README.md").read_text()
    commands = [line.strip() for line in readme.splitlines()
                if line.strip().startswith("python benchmarks/bench_perception.py")]
    assert commands
    args = shlex.split(commands[0])[2:] + ["--scenes", "3", "--jobs", "1",
                                           "--out", str(tmp_path)]
    out = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_perception.py"),
                          *args], capture_output=True, text=True, timeout=300, cwd=REPO)
    assert out.returncode == 0, out.stderr[-2000:]
    preset = args[args.index("--presets") + 1]
    summary = json.loads((tmp_path / f"{preset}.json").read_text())
    assert summary["scenes"] == 3 and summary["objects"] == 27
    assert summary["readings"] == 5 * (27 - summary["missed"])
    assert (tmp_path / f"{preset}.png").stat().st_size > 1000
    assert (tmp_path / f"{preset}-sample-0.png").exists()
    assert "| `" + preset + "` | 3 |" in (tmp_path / "README.md").read_text()
