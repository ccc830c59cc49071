"""
A half-finished demonstration carries on when the observer or the world restarts.

A person's half-finished demonstration carries on when the observer or the world is
SIGKILLed and restarted (real world and observer with a session, a private ROS_HOME):
the demonstration has every placement, once, and a retried finish changes nothing.

Before, a restarted observer had forgotten the scene and its placements (finish: "not
placed: b0, b1"), and a restarted world showed a new scene.
"""
from __future__ import annotations

import os

import pytest

from conftest import node_command
from test_world_owner import call, place, reset
from test_world_restart import kill


@pytest.fixture
def demonstrations(ros_node):
    from pbd_msgs.msg import Demonstration
    from pbd_tools import graph
    from pbd_tools.qos import profile

    seen: list = []
    subscription = ros_node.create_subscription(Demonstration, graph.DEMONSTRATIONS.path,
                                                seen.append, profile(graph.DEMONSTRATIONS))
    yield seen
    ros_node.destroy_subscription(subscription)


def start(spawn, tmp_path, exe: str):
    env = dict(os.environ, ROS_HOME=str(tmp_path / "ros_home"))
    params = {"image_width": 0} if exe == "world" else {}
    child = spawn(node_command("pbd_sim", exe, session="teach", **params), env=env)
    if exe == "world":
        child.wait_for_output("tabletop ready", 60)
    return child   # the observer is ready when its finish service answers


def finish(graph_client, request_id=""):
    from pbd_msgs.srv import FinishDemonstration
    return call(graph_client, FinishDemonstration, "/pbd/observer/finish",
                FinishDemonstration.Request(instructor="human", request_id=request_id))


def observer_sees(graph_client, missing: list[str]) -> None:
    """Wait until the observer's finish names exactly ``missing`` as not placed."""
    expected = f"not placed: {', '.join(missing)}"
    answers = []

    def seen():
        answers.append(finish(graph_client, request_id="probe"))   # never stored: fails
        return answers[-1].message.endswith(expected)
    assert graph_client.spin_until(seen, 60), f"observer: {answers[-1].message!r}, " \
                                              f"expected {expected!r}"


@pytest.mark.parametrize("killed", ["observer", "world"])
def test_a_half_finished_demonstration_carries_on_after_a_restart(
        spawn, tmp_path, graph_client, demonstrations, killed):
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg

    nodes = {exe: start(spawn, tmp_path, exe) for exe in ("world", "observer")}
    loaded = reset(graph_client, seed=21)
    assert loaded.success, loaded.message
    plan = list(demonstrate(scene_from_msg(loaded.scene), PAPER_TASK).items())
    for block, place_id in plan[:2]:
        assert place(graph_client, block, place_id).success
    observer_sees(graph_client, [b for b, _ in plan[2:]])

    kill(nodes[killed])
    # A placement while the observer is down: the world sends it to the observer that
    # connects. (While the world is down nothing can be placed.)
    if killed == "observer":
        assert place(graph_client, *plan[2]).success
    nodes[killed] = start(spawn, tmp_path, killed)
    for block, place_id in plan[2 if killed == "world" else 3:]:
        done = place(graph_client, block, place_id, request_id=f"place-{block}")
        assert done.success, done.message

    answers = []

    def finished():
        answers.append(finish(graph_client, request_id="finish-1"))
        return answers[-1].success
    assert graph_client.spin_until(finished, 60), answers[-1].message
    done = answers[-1]
    assert done.demonstration_id == f"demo-{loaded.scene.scene_id}"
    again = finish(graph_client, request_id="finish-1")
    assert (again.success, again.demonstration_id, again.message) == \
        (True, done.demonstration_id, done.message)
    assert graph_client.spin_until(
        lambda: any(d.demonstration_id == done.demonstration_id for d in demonstrations), 30)
    graph_client.spin_until(lambda: False, 1.0)   # a second publication would arrive
    mine = [d for d in demonstrations if d.demonstration_id == done.demonstration_id]
    assert len(mine) == 1, f"published {len(mine)} times"
    positives = {i.block_id: i.place_id for i in mine[0].instances if i.label == 1}
    assert positives == dict(plan)
    assert all(child.popen.poll() is None for child in nodes.values())


def test_a_finish_the_observer_cannot_vouch_for_yet_is_busy_and_changes_nothing(
        spawn, tmp_path, graph_client, demonstrations):
    # The caller names its scene and counts its placements; an observer that has not
    # heard of them (yet) answers busy (the caller tries again), and publishes nothing.
    from pbd_msgs.srv import FinishDemonstration
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg

    for exe in ("world", "observer"):
        start(spawn, tmp_path, exe)
    # Request ids throughout: the tests before SIGKILLed a world and an observer, which DDS
    # still lists for a while, so a request may go to a dead server (and is sent again).
    loaded = reset(graph_client, seed=22, request_id="vouch-reset")
    assert loaded.success, loaded.message
    scene_id = loaded.scene.scene_id
    plan = demonstrate(scene_from_msg(loaded.scene), PAPER_TASK)
    for block, place_id in plan.items():
        assert place(graph_client, block, place_id, request_id=f"vouch-{block}").success
    asked = iter(range(10_000))

    def ask(**fields):
        fields.setdefault("request_id", f"vouch-ask-{next(asked)}")   # busy: never kept
        return call(graph_client, FinishDemonstration, "/pbd/observer/finish",
                    FinishDemonstration.Request(instructor="human", **fields))
    elsewhere = ask(scene_id="task1-s999-zzzzzz", placements=len(plan))
    assert (elsewhere.success, elsewhere.busy) == (False, True), elsewhere.message
    assert "task1-s999-zzzzzz" in elsewhere.message
    # Until the observer has the scene it says so; then it counts what it heard of.
    counted = []

    def scene_known():
        counted.append(ask(scene_id=scene_id, placements=len(plan) + 1))
        assert (counted[-1].success, counted[-1].busy) == (False, True), counted[-1].message
        return "not heard of scene" not in counted[-1].message
    assert graph_client.spin_until(scene_known, 60), counted[-1].message
    assert f"of the {len(plan) + 1} placements in scene {scene_id}" in counted[-1].message

    answers = []

    def finished():
        answers.append(ask(scene_id=scene_id, placements=len(plan), request_id="f"))
        assert answers[-1].success or answers[-1].busy, answers[-1].message
        return answers[-1].success
    assert graph_client.spin_until(finished, 60), answers[-1].message
    assert not answers[-1].busy
    assert graph_client.spin_until(lambda: demonstrations, 30)
    graph_client.spin_until(lambda: False, 1.0)
    assert [d.demonstration_id for d in demonstrations] == [f"demo-{scene_id}"]


def test_a_restarted_observer_sends_its_demonstrations_again_from_its_file(
        spawn, tmp_path, graph_client, demonstrations):
    # One line per demonstration in observer-demonstrations.jsonl; a session saved before
    # that file existed has observer-demonstrations.json, which is read and carried over.
    import json

    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg
    from pbd_tools.message_data import message_to_ordereddict as msg_to_data

    folder = tmp_path / "ros_home" / "pbd" / "sessions" / "teach"
    nodes = {exe: start(spawn, tmp_path, exe) for exe in ("world", "observer")}
    loaded = reset(graph_client, seed=23, request_id="history-reset")
    assert loaded.success, loaded.message
    for block, place_id in demonstrate(scene_from_msg(loaded.scene), PAPER_TASK).items():
        assert place(graph_client, block, place_id, request_id=f"history-{block}").success
    answers = []

    def finished():
        answers.append(finish(graph_client, request_id="history-finish"))
        return answers[-1].success
    assert graph_client.spin_until(finished, 60), answers[-1].message
    demo_id = answers[-1].demonstration_id

    def copies(n):
        return graph_client.spin_until(
            lambda: [d.demonstration_id for d in demonstrations] == [demo_id] * n, 30)
    assert copies(1)
    lines = (folder / "observer-demonstrations.jsonl").read_text().splitlines()
    assert [json.loads(line)["demonstration_id"] for line in lines] == [demo_id]

    kill(nodes["observer"])
    nodes["observer"] = start(spawn, tmp_path, "observer")
    assert copies(2), [d.demonstration_id for d in demonstrations]
    assert msg_to_data(demonstrations[1]) == msg_to_data(demonstrations[0])

    kill(nodes["observer"])
    (folder / "observer-demonstrations.jsonl").unlink()
    (folder / "observer-demonstrations.json").write_text(
        json.dumps({"demonstrations": [msg_to_data(demonstrations[0])]}))
    nodes["observer"] = start(spawn, tmp_path, "observer")
    assert copies(3), [d.demonstration_id for d in demonstrations]
    assert msg_to_data(demonstrations[2]) == msg_to_data(demonstrations[0])
    lines = (folder / "observer-demonstrations.jsonl").read_text().splitlines()
    assert [json.loads(line)["demonstration_id"] for line in lines] == [demo_id]
    assert not (folder / "observer-demonstrations.json").exists()
