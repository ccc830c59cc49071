"""
The observer builds demonstrations from what the camera saw (``source:=camera``), over DDS.

One module-scoped graph (world, perception, observer, each its own process) serves every
test, each in a scene of its own:

- the perception node SIGKILLed in the middle of a demonstration: the placements made
  while it is down are not seen by anyone, and a Finish then answers busy (no frame newer
  than the last placement). When a new perception node comes up it reads the world's
  newest frame, and the demonstration is built from it: every block on the place it was
  put on, the readings the world's truth, a score for each, nothing lost;
- the camera's stream dropping frames: the perception node stopped (SIGSTOP) while the
  instructor places blocks, so the frames of those moves are never read; a Finish
  answers busy, and once the node goes on (SIGCONT) and reads the newest frame the
  demonstration is built from it, every block where it was put;
- a Finish with no frame newer than the last placement (perception down, frames
  dropped) answers busy for ``frame_wait`` seconds, then refuses with the reason.
"""
from __future__ import annotations

import signal
import time

import pytest

from conftest import node_command
from test_observer_restart import demonstrations  # noqa: F401 (a fixture)
from test_world_owner import place, reset
from test_world_restart import kill

FRAME_WAIT = 3.0


def start_perception(module_spawn):
    child = module_spawn(node_command("pbd_sim", "perception"))
    child.wait_for_output("perception ready", 60)
    return child


@pytest.fixture(scope="module")
def nodes(module_spawn):
    children = {"world": module_spawn(node_command("pbd_sim", "world", image_width=0,
                                                   camera_noise="realistic")),
                "observer": module_spawn(node_command("pbd_sim", "observer", source="camera",
                                                      frame_wait=FRAME_WAIT)),
                "perception": start_perception(module_spawn)}
    children["world"].wait_for_output("tabletop ready", 60)
    return children


def finish(graph_client, scene_id: str, placements: int, request_id: str):
    from pbd_msgs.srv import FinishDemonstration
    return graph_client.call(FinishDemonstration, "/pbd/observer/finish",
                             FinishDemonstration.Request(instructor="human", scene_id=scene_id,
                                                         placements=placements,
                                                         request_id=request_id))


def finish_when_not_busy(graph_client, scene_id, placements, request_id, timeout=60.0):
    """Call finish again while it answers busy (as the instructor does); the last answer."""
    answers = []

    def answered():
        answers.append(finish(graph_client, scene_id, placements, request_id))
        return not answers[-1].busy
    assert graph_client.spin_until(answered, timeout), answers[-1].message
    return answers


def seen_frame(graph_client, ros_node, stamp_ns: int):
    """Wait until /pbd/detections carries a frame stamped ``stamp_ns`` or later."""
    from pbd_msgs.msg import Detections
    from pbd_tools import graph
    from pbd_tools.qos import profile

    got = []
    sub = ros_node.create_subscription(Detections, graph.DETECTIONS.path, got.append,
                                       profile(graph.DETECTIONS))
    try:
        return graph_client.spin_until(
            lambda: any(d.header.stamp.sec * 10**9 + d.header.stamp.nanosec >= stamp_ns
                        for d in got), 180)   # a node let go after a stall reads its backlog first
    finally:
        ros_node.destroy_subscription(sub)


def stamp_of(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_a_killed_perception_node_loses_nothing_of_the_demonstration(
        nodes, module_spawn, graph_client, ros_node, demonstrations):  # noqa: F811
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg
    from pbd_sim.perception.seen_demonstration import PERCEIVED_FEATURES

    loaded = reset(graph_client, seed=31, request_id="kill-reset")
    assert loaded.success, loaded.message
    scene = scene_from_msg(loaded.scene)
    plan = list(demonstrate(scene, PAPER_TASK).items())
    assert seen_frame(graph_client, ros_node, stamp_of(loaded.scene))
    for block, place_id in plan[:2]:
        done = place(graph_client, block, place_id, request_id=f"kill-{block}")
        assert done.success, done.message
        assert seen_frame(graph_client, ros_node, stamp_of(done.placement))
    kill(nodes["perception"])
    for block, place_id in plan[2:]:
        done = place(graph_client, block, place_id, request_id=f"kill-{block}")
        assert done.success, done.message
    early = finish(graph_client, scene.scene_id, len(plan), "kill-early")
    assert (early.success, early.busy) == (False, True), early.message
    assert "no camera frame newer than the last placement" in early.message

    nodes["perception"] = start_perception(module_spawn)
    assert seen_frame(graph_client, ros_node, stamp_of(done.placement))
    answers = finish_when_not_busy(graph_client, scene.scene_id, len(plan), "kill-finish")
    done = answers[-1]
    assert done.success, done.message
    assert graph_client.spin_until(
        lambda: any(d.demonstration_id == done.demonstration_id for d in demonstrations), 30)
    demo = next(d for d in demonstrations if d.demonstration_id == done.demonstration_id)
    positives = {i.block_id: i.place_id for i in demo.instances if i.label == 1}
    assert positives == dict(plan)
    # the camera's readings are the world's truth here (realistic noise reads right)
    truth = {(b.id, q.id): [b.attributes[a] for a in b.attributes]
             + [q.attributes[a] for a in q.attributes] for b in scene.blocks
             for q in scene.places}
    assert {(i.block_id, i.place_id): list(i.values) for i in demo.instances} == truth
    scored = {s.object_id: dict(zip(s.attributes, s.scores)) for s in demo.scores}
    assert set(scored) == {o.id for o in scene.blocks + scene.places}
    seen = {f.split(".")[1] for f in PERCEIVED_FEATURES}
    assert all(set(row) == seen and all(0.5 < v <= 1.0 for v in row.values())
               for row in scored.values())
    assert all(child.popen.poll() is None for child in nodes.values())


def test_frames_dropped_while_perception_stalls_lose_nothing(
        nodes, graph_client, ros_node, demonstrations):  # noqa: F811
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg

    loaded = reset(graph_client, seed=33, request_id="stall-reset")
    assert loaded.success, loaded.message
    scene = scene_from_msg(loaded.scene)
    plan = list(demonstrate(scene, PAPER_TASK).items())
    assert seen_frame(graph_client, ros_node, stamp_of(loaded.scene))
    nodes["perception"].send_signal(signal.SIGSTOP)
    try:
        for block, place_id in plan:
            done = place(graph_client, block, place_id, request_id=f"stall-{block}")
            assert done.success, done.message
        stalled = finish(graph_client, scene.scene_id, len(plan), "stall-early")
        assert (stalled.success, stalled.busy) == (False, True), stalled.message
        assert "no camera frame newer than the last placement" in stalled.message
    finally:
        nodes["perception"].send_signal(signal.SIGCONT)
    # the stalled node reads what it was sent first; the newest frame comes in the end
    assert seen_frame(graph_client, ros_node, stamp_of(done.placement))
    done = finish_when_not_busy(graph_client, scene.scene_id, len(plan), "stall-finish")[-1]
    assert done.success, done.message
    assert graph_client.spin_until(
        lambda: any(d.demonstration_id == done.demonstration_id for d in demonstrations), 30)
    demo = next(d for d in demonstrations if d.demonstration_id == done.demonstration_id)
    assert {i.block_id: i.place_id for i in demo.instances if i.label == 1} == dict(plan)
    assert nodes["perception"].popen.poll() is None


def test_a_finish_without_a_fresh_frame_waits_its_bound_then_refuses(
        nodes, module_spawn, graph_client, ros_node):
    loaded = reset(graph_client, seed=32, request_id="wait-reset")
    assert loaded.success, loaded.message
    assert seen_frame(graph_client, ros_node, stamp_of(loaded.scene))
    kill(nodes["perception"])
    done = place(graph_client, "b0", "p0", request_id="wait-b0")
    assert done.success, done.message
    began = time.monotonic()
    answers = finish_when_not_busy(graph_client, loaded.scene.scene_id, 1, "wait-finish")
    waited = time.monotonic() - began
    refused = answers[-1]
    assert not refused.success and not refused.busy
    assert "after waiting 3 s (frame_wait)" in refused.message, refused.message
    assert len(answers) > 1 and all(a.busy for a in answers[:-1])
    assert waited >= FRAME_WAIT * 0.9
    nodes["perception"] = start_perception(module_spawn)   # the graph as it was
