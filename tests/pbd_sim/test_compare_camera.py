"""
``pbd compare --observer camera``: the learners on demonstrations rendered, perceived, observed.

The camera's demonstrations are checked against the world's truth, an independent
reference: under the ``none`` preset perception reads every object right, so the camera
observer's record of a demonstration is the truth's, instance for instance, and the
learners' runs on the two observers are the same. The documented command (docs/cli.md)
runs as a user runs it, twice: a fixed seed reproduces its results file (all but the
measured times), on one worker process and on two.
"""
from __future__ import annotations

import json
from pathlib import Path
import re
import subprocess

import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.experiments.camera_rig import close_rigs, rig, SharedRecords
from pbd_sim.experiments.mistakes import camera, Condition, ErringInstructor
from pbd_sim.experiments.runner import comparable, task_rng
from pbd_sim.instructors import RandomInstructor
from pbd_sim.world import TabletopWorld

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 600


def documented_command() -> list[str]:
    """Return the ``pbd compare --observer camera`` example of docs/cli.md as arguments."""
    text = (REPO / "docs" / "cli.md").read_text()
    line = re.search(r"^ *\$ \./pbd (compare --observer camera [^\n]+)$", text, flags=re.M)
    assert line, "docs/cli.md shows no `./pbd compare --observer camera` example"
    return line.group(1).split()


@pytest.fixture(autouse=True)
def _rigs_closed_after():
    """Close this process's rigs after each test: free its one EGL world for the next."""
    yield
    close_rigs()


def test_the_camera_reads_the_truth_under_the_none_preset():
    """Each record the camera observer makes equals the world's truth, with mistakes too."""
    shared = SharedRecords("none")
    rule = mt.TASKS["task2"]
    scenes = RandomInstructor(rule, task_rng(3, "task2"))
    for k in range(3):
        scene = scenes.next_scene()
        placed = mt.demonstrate(scene, rule)
        if k == 2:                         # a wrong placement is seen where it was made
            first = scene.blocks[0].id
            placed[first] = next(q.id for q in scene.places if q.id != placed[first])
        seen = shared.observe(scene, rule, placed)
        truth = mt.demonstration_record(scene, rule, placed)
        for key in ("features", "instances", "labels", "blocks", "places"):
            assert seen[key] == truth[key], (k, key)
        assert seen["status"] == []
    assert [s.wrong for s in shared.seen.values()] == [0, 0, 0]
    # asked again, a demonstration is not rendered again
    shared.observe(scene, rule, placed)
    assert len(shared.seen) == 3


def test_a_learner_sees_the_same_runs_through_the_camera_and_the_truth_at_none():
    condition = Condition("mistakes-1", mistakes=1, demos=3, learners=("robust",))
    shared = SharedRecords("none")
    truth = ErringInstructor(condition, "task1", 0)
    seen = ErringInstructor(condition, "task1", 0, observer=shared.observe)
    for _ in range(3):
        a, b = truth.next_record(), seen.next_record()
        assert (a["instances"], a["labels"]) == (b["instances"], b["labels"])
    assert truth.mistakes == seen.mistakes
    with pytest.raises(ValueError, match="misreads by itself"):
        ErringInstructor(Condition("m", misread_rate=0.1), "task1", 0, observer=shared.observe)


def test_a_second_world_of_the_process_renders_with_tiny_and_leaves_the_rig_whole():
    """
    Only the rig renders with EGL: pybullet's plugin serves one client per process.

    A second world that loaded it left the rig's frames empty (a record of no instances,
    even after the second world closed), a failure that came and went with the tests a
    pytest worker ran before. Now the rig's records stay the truth's through a second
    world's life.
    """
    close_rigs()
    rule = mt.TASKS["task1"]
    scene = RandomInstructor(rule, task_rng(3, "task1")).next_scene()
    placed = mt.demonstrate(scene, rule)
    truth = mt.demonstration_record(scene, rule, placed)

    def rig_reads_the_truth() -> bool:
        record, _ = rig("auto").record(scene, placed, "none")
        return (record["instances"], record["labels"]) == (truth["instances"],
                                                           truth["labels"])

    assert rig_reads_the_truth() and rig("auto").world.renderer == "egl"
    with TabletopWorld(renderer="auto") as second:
        assert second.renderer == "tiny"
        second.load_scene(scene)
        assert second.camera_frame().renderer == "tiny"
        with pytest.raises(RuntimeError, match="one per process"):
            TabletopWorld(renderer="egl")
        assert rig_reads_the_truth()
    assert rig_reads_the_truth()
    close_rigs()                       # EGL is free again once its world has closed
    with TabletopWorld(renderer="auto") as after:
        assert after.renderer == "egl"
    assert rig_reads_the_truth()


def test_demonstrations_to_the_true_set_count_runs_that_never_settle_as_beyond():
    class R:
        def __init__(self, flags):
            self.learner, self.certain, self.reported = "exact", flags, flags
    runs = [R([False, True, True]), R([True, True, True]), R([False, False, False])]
    assert camera.settled([False, True, True]) == 2
    assert camera.to_true_set(runs) == {"median": 2, "p90": None, "horizon": 3,
                                        "not_reached": 1}


def test_the_documented_command_compares_the_observers_and_reproduces(pbd_exe, tmp_path):
    args = documented_command()
    out = [tmp_path / "one", tmp_path / "two"]
    runs = []
    for folder, jobs in zip(out, ("1", "2")):
        argv = [a if a != "/tmp/camera" else str(folder) for a in args]
        done = subprocess.run([pbd_exe, *argv, "--jobs", jobs], capture_output=True,
                              text=True, timeout=TIMEOUT)
        assert done.returncode == 0, done.stderr[-2000:]
        preset = argv[argv.index("--camera-noise") + 1]
        assert (folder / f"compare-camera-{preset}.png").stat().st_size > 0
        assert "## Against the anchor" in (folder / f"compare-camera-{preset}.md").read_text()
        runs.append(json.loads((folder / f"compare-camera-{preset}.json").read_text()))
    assert comparable(runs[0]) == comparable(runs[1])
    data = runs[0]
    assert data["perception"]["wrong_readings"] == 0 and data["perception"]["frames"] > 0
    by_observer = {}
    for r in data["runs"]:
        key = (r["condition"], r["learner"], r["task"], r["seed"])
        by_observer.setdefault(r["observer"], {})[key] = (r["reported"], r["certain"])
    assert by_observer["camera"] == by_observer["truth"]
    assert len(by_observer["camera"]) == 2 * 2 * len(mt.TASKS)     # 2 conditions x 2 learners
    s = data["summary"]["clean"]["exact"]
    assert s["camera"]["within"] == np.mean(
        [c[-1] for (cond, lr, _, _), (_, c) in by_observer["camera"].items()
         if cond == "clean" and lr == "exact"])


@pytest.mark.parametrize("extra, message", [
    (["--suite", "mistakes"], "runs its own conditions"),
    (["--misread-rate", "0.01"], "no --misread-rate"),
    (["--learner", "cleanlab"], "unknown learner cleanlab"),
])
def test_the_camera_command_refuses_what_it_does_not_run(pbd_exe, tmp_path, extra, message):
    done = subprocess.run([pbd_exe, "compare", "--observer", "camera", *extra,
                           "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert done.returncode == 2 and message in done.stderr, done.stderr[-500:]


def test_camera_options_need_the_camera_observer(pbd_exe, tmp_path):
    done = subprocess.run([pbd_exe, "compare", "--camera-noise", "hard", "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 2 and "is for --observer camera" in done.stderr
