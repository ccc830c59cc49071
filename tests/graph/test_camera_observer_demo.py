"""
``make demo ARGS="observer:=camera"``: the whole graph learns task1 from what the camera saw.

The demo runs as issue 25 gives it (the teach graph, the observer with ``source:=camera``
and the perception node it starts) while ``pbd record`` records it, and must end with the
instructor's "summary: learned task1" and exit 0. Then the bag, decoded by the rosbags
library, is held against the world's truth that it also recorded (an independent
reference: the observer never reads the placements' targets nor the scene's visual
attributes):

- the declared schema names the perceived features, and every demonstration scores
  each reading of every object of its scene;
- each demonstration's instances are the ones the world's scene and the instructor's
  placements in it give (``pbd_sim.matching_task.instances``): which block went where,
  seen at Finish, and every value, the perceived ones (read right at ``realistic``) and
  f1..f10 (the scene's non-visual sensors);
- the learner learnt from them (a model for each demonstration).
"""
from __future__ import annotations

import re
import signal

import pytest

from conftest import REPO
from test_camera_bag import bag_messages

EXAMPLE = "observer:=camera"
TOPICS = ("/pbd/schema", "/pbd/demonstrations", "/pbd/scene", "/pbd/placements",
          "/pbd/model")


@pytest.fixture(scope="module")
def camera_demo(module_spawn, tmp_path_factory, pbd_exe):
    folder = tmp_path_factory.mktemp("camera-observer-demo")
    bag = folder / "teaching"
    recorder = module_spawn([pbd_exe, "record", "-o", str(bag)])
    recorder.wait_for_output("topics the graph declares, before their publishers appear")
    demo = module_spawn(["make", "--no-print-directory", "demo",
                         f"ARGS={EXAMPLE} database:={folder / 'demos.sqlite3'}"], cwd=REPO)
    code = demo.wait(1200)
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(120) == 0, recorder.output()
    return code, demo.output(), bag_messages(bag, TOPICS)


def test_the_camera_observer_demo_learns_task1_and_exits_0(camera_demo):
    code, out, _ = camera_demo
    assert code == 0, out[-6000:]
    assert re.search(r"\[instructor\] summary: learned task1 after \d+ demonstrations", out), \
        out[-6000:]
    assert "Traceback" not in out, out[-6000:]


def test_its_demonstrations_are_the_camera_s_and_agree_with_the_world(camera_demo):
    from pbd_msgs.msg import Placement

    from pbd_sim.matching_task import FEATURE_NAMES, instances
    from pbd_sim.nodes.scene_msgs import scene_from_msg
    from pbd_sim.perception.seen_demonstration import PERCEIVED_FEATURES

    _, out, got = camera_demo
    schemas = got["/pbd/schema"]
    assert schemas and all(list(s.perceived_features) == list(PERCEIVED_FEATURES)
                           for s in schemas)
    demos = {d.demonstration_id: d for d in got["/pbd/demonstrations"]}
    learned = int(re.search(r"summary: learned task1 after (\d+) demonstrations", out)[1])
    assert len(demos) == learned, sorted(demos)
    scenes = {s.scene_id: scene_from_msg(s) for s in got["/pbd/scene"]}
    placed: dict[str, dict[str, str]] = {}
    for p in got["/pbd/placements"]:    # in the order recorded: the last one of a block holds
        if p.placed_by == Placement.PLACED_BY_INSTRUCTOR and p.success:
            placed.setdefault(p.scene_id, {})[p.block_id] = p.place_id
    seen = {f.split(".", 1)[1] for f in PERCEIVED_FEATURES}
    for demo_id, demo in demos.items():
        scene = scenes[demo.scene_id]
        assert list(demo.feature_names) == list(FEATURE_NAMES)
        want = sorted((b, q, list(v), label)
                      for b, q, v, label in instances(scene, placed[demo.scene_id]))
        have = sorted((i.block_id, i.place_id, list(i.values), i.label)
                      for i in demo.instances)
        assert have == want, demo_id
        scored = {s.object_id: dict(zip(s.attributes, s.scores)) for s in demo.scores}
        assert set(scored) == {o.id for o in scene.blocks + scene.places}, demo_id
        assert all(set(row) == seen and all(0.0 < v <= 1.0 for v in row.values())
                   for row in scored.values()), demo_id
    models = got["/pbd/model"]
    assert {m.last_demonstration_id for m in models} >= set(demos)
    assert max(m.demonstrations for m in models) == learned
