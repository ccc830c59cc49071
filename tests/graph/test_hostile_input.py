"""
Hostile or careless input that the nodes took before, now refused.

From a raw rclpy client to real learner, observer, world and executor nodes over DDS
(issue "What a person, a ROS 2 user and a hostile client still hit").

Before: a 10 MB demonstration id or instructor name was stored and sent again in every
history; a refusal quoted a 10 MB execution id back on /pbd/status and /diagnostics; a copy
of a stored demonstration under a new id counted twice; a scene of no blocks was loaded; a
refused goal or parameter left the node ERROR on /diagnostics for good.
"""
from __future__ import annotations

import pytest

from conftest import demonstration_msg, node_command, task_records
from malformed import StatusWatch

LEARNER, OBSERVER, WORLD, EXECUTOR = "/pbd/learner", "/pbd/observer", "/pbd/world", "/pbd/executor"
HUGE = "x" * 10_000_000
# A report quotes a prefix of bad input; its whole text stays far below a kilobyte or two.
SHORT = 3000


@pytest.fixture(scope="module")
def nodes(module_spawn, tmp_path_factory):
    db = tmp_path_factory.mktemp("hostile") / "demos.sqlite3"
    children = {
        "learner": module_spawn(node_command("pbd_learner", "learner", database=db,
                                             fresh_start=True)),
        "observer": module_spawn(node_command("pbd_sim", "observer")),
        "world": module_spawn(node_command("pbd_sim", "world", image_width=0)),
        "executor": module_spawn(node_command("pbd_sim", "executor", auto_execute=False)),
    }
    children["learner"].wait_for_output("stored demonstrations")
    children["world"].wait_for_output("tabletop ready")
    return children


@pytest.fixture(scope="module")
def watch(ros_node):
    return {name: StatusWatch(ros_node, name) for name in (LEARNER, OBSERVER, WORLD, EXECUTOR)}


@pytest.fixture(scope="module")
def diagnostics(ros_node):
    """Every DiagnosticStatus on /diagnostics, by node name."""
    from diagnostic_msgs.msg import DiagnosticArray
    from pbd_tools import graph
    from pbd_tools.qos import profile

    seen: dict[str, list] = {}
    ros_node.create_subscription(
        DiagnosticArray, graph.DIAGNOSTICS.path,
        lambda a: [seen.setdefault(s.name, []).append(s) for s in a.status],
        profile(graph.DIAGNOSTICS, 1000))
    return seen


@pytest.fixture(scope="module")
def records():
    return task_records(3, seed=31)


def stored_ids(graph_client, history) -> list[str]:
    assert graph_client.spin_until(lambda: history, 30), "no history"
    return [d.demonstration_id for d in history[-1].demonstrations]


def warned_then_cleared(graph_client, diagnostics, node: str, message: str) -> None:
    """Wait for the refusal as WARN (never ERROR) on /diagnostics, then for the node OK."""
    from diagnostic_msgs.msg import DiagnosticStatus

    def shown():
        return [d for d in diagnostics.get(node, []) if message in d.message]
    assert graph_client.spin_until(lambda: shown(), 30), (node, message)
    assert {d.level for d in shown()} <= {DiagnosticStatus.WARN, DiagnosticStatus.OK}
    # diagnostic_updater style: the warning passes (5 s), the node says it runs again.
    assert graph_client.spin_until(lambda: any(
        d.level == DiagnosticStatus.OK and d.message.startswith("running; last warning")
        and message in d.message for d in shown()), 60), [
            (d.level, d.message[:80]) for d in diagnostics[node][-5:]]


def test_a_10mb_id_or_name_is_refused_quoting_a_prefix_and_not_stored(
        nodes, graph_client, watch, history, records):
    from pbd_msgs.msg import NodeStatus

    learner = watch[LEARNER]
    good = demonstration_msg("hostile-good-1", records[0])
    graph_client.demo_pub.publish(good)
    graph_client.wait_model(lambda m: m.last_demonstration_id == "hostile-good-1")
    for field, words in (("demonstration_id", "demonstration id 'xxx"),
                         ("instructor", "instructor 'xxx")):
        msg = demonstration_msg("hostile-long-name", records[1])
        setattr(msg, field, HUGE)
        start = len(learner.seen)
        graph_client.demo_pub.publish(msg)
        status = learner.wait(lambda s: "longer than 128 characters" in s.message, after=start)
        assert status.level == NodeStatus.WARN and words in status.message, status.message
        assert len(status.message) < SHORT and len(status.subject) <= 80
    assert stored_ids(graph_client, history) == ["hostile-good-1"]
    assert all(len(s.message) < SHORT for s in learner.seen)
    assert all(len(d.instructor) < 200 for d in history[-1].demonstrations)


def test_a_copy_under_a_new_id_with_the_same_scene_counts_once(
        nodes, graph_client, watch, history, diagnostics, records):
    from pbd_msgs.msg import NodeStatus

    original = demonstration_msg("hostile-scene-1", records[2])
    graph_client.demo_pub.publish(original)
    graph_client.wait_model(lambda m: m.last_demonstration_id == "hostile-scene-1")
    models = len(graph_client.models)
    copy = demonstration_msg("hostile-scene-1-copy", records[2])
    start = len(watch[LEARNER].seen)
    graph_client.demo_pub.publish(copy)
    status = watch[LEARNER].wait(lambda s: s.subject == "hostile-scene-1-copy", after=start)
    assert status.level == NodeStatus.WARN
    assert (f"scene {original.scene_id} is demonstrated already, by hostile-scene-1: one "
            "demonstration per scene") in status.message, status.message
    # The same id again is a quiet re-delivery: still one demonstration of that scene.
    graph_client.demo_pub.publish(original)
    ids = stored_ids(graph_client, history)
    assert ids.count("hostile-scene-1") == 1 and "hostile-scene-1-copy" not in ids
    assert len(graph_client.models) == models
    warned_then_cleared(graph_client, diagnostics, LEARNER, "is demonstrated already")


def test_a_refused_parameter_is_a_warning_that_clears(nodes, graph_client, diagnostics):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    answer = graph_client.call(SetParameters, f"{LEARNER}/set_parameters", SetParameters.Request(
        parameters=[Parameter(name="strategy", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value="no-such-strategy"))]))
    assert not answer.results[0].successful
    warned_then_cleared(graph_client, diagnostics, LEARNER, "no-such-strategy")


def test_the_observer_refuses_a_10mb_instructor_name(nodes, graph_client, watch):
    from pbd_msgs.srv import FinishDemonstration
    from pbd_tools import graph

    answer = graph_client.call(FinishDemonstration, graph.OBSERVER_FINISH.path,
                               FinishDemonstration.Request(instructor=HUGE))
    assert not answer.success
    assert answer.message.startswith("instructor 'xxx") and "longer than 128" in answer.message
    assert len(answer.message) < SHORT
    status = watch[OBSERVER].wait(lambda s: "longer than 128" in s.message)
    assert len(status.message) < SHORT


def scene_msg(seed: int = 4):
    from pbd_sim.matching_task import scene_from_seed, TASKS
    from pbd_sim.nodes.scene_msgs import scene_to_msg

    return scene_to_msg(scene_from_seed(TASKS["task1"], seed, scene_id=f"hostile-{seed}"))


@pytest.mark.parametrize("empty", ["blocks", "places"])
def test_the_world_refuses_a_scene_of_no_blocks_or_no_places(nodes, graph_client, empty):
    from pbd_msgs.srv import ResetScene

    scene = scene_msg()
    setattr(scene, empty, [])
    answer = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                               ResetScene.Request(use_given_scene=True, scene=scene))
    assert not answer.success and not answer.busy
    assert "a scene needs at least one of each" in answer.message, answer.message
    assert f"0 {empty}" in answer.message


def test_a_refused_pick_place_is_a_warning_that_clears(nodes, graph_client, diagnostics):
    from pbd_msgs.action import PickPlace
    from pbd_msgs.srv import ResetScene
    from pbd_tools.action_client import ActionClient

    loaded = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                               ResetScene.Request(use_given_scene=True, scene=scene_msg(5)))
    assert loaded.success, loaded.message
    client = ActionClient(graph_client.node, PickPlace, "/pbd/world/pick_place")
    try:
        assert graph_client.spin_until(client.server_is_ready, 60), "no pick_place server"
        sent = client.send_goal_async(PickPlace.Goal(block_id="b0", place_id="p9",
                                                     placed_by="robot"))
        assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
        result = sent.result().get_result_async()
        assert graph_client.spin_until(result.done, 120), "pick_place gave no result"
        assert not result.result().result.success
    finally:
        client.destroy()
    warned_then_cleared(graph_client, diagnostics, WORLD, "p9")


def test_the_world_refuses_a_10mb_request_id_and_quotes_a_prefix(nodes, graph_client, watch):
    from pbd_msgs.srv import PlaceBlock, ResetScene

    for srv, name, request in (
            (PlaceBlock, "/pbd/world/place_block",
             PlaceBlock.Request(block_id="b0", place_id="p0", placed_by="instructor",
                                request_id=HUGE)),
            (PlaceBlock, "/pbd/world/place_block",
             PlaceBlock.Request(block_id=HUGE, place_id="p0", placed_by="instructor")),
            # the probe of benchmarks/hostile_probe.py found these two taken: a 10 MB
            # requester placed the block, a 10 MB placed_by came back whole in the refusal
            (PlaceBlock, "/pbd/world/place_block",
             PlaceBlock.Request(block_id="b0", place_id="p0", placed_by="instructor",
                                requester=HUGE)),
            (PlaceBlock, "/pbd/world/place_block",
             PlaceBlock.Request(block_id="b0", place_id="p0", placed_by=HUGE)),
            (ResetScene, "/pbd/world/reset_scene",
             ResetScene.Request(seed=3, request_id=HUGE))):
        answer = graph_client.call(srv, name, request)
        assert not answer.success and "longer than 128 characters" in answer.message
        assert len(answer.message) < SHORT, len(answer.message)
    assert all(len(s.message) < SHORT for s in watch[WORLD].seen)


def test_a_judge_of_a_10mb_execution_id_publishes_no_megabytes(
        nodes, graph_client, watch, diagnostics):
    """The executor quotes the id it refuses; its status texts are bounded centrally."""
    from pbd_msgs.srv import Judge
    from pbd_tools import graph

    start = len(watch[EXECUTOR].seen)
    # Resent while unanswered (a refusal, the same each time): the test's new client can
    # send before the executor's reply writer has matched it, and the reply is lost (a
    # fresh clone's run waited 60 s for it).
    answer = graph_client.call(Judge, graph.JUDGE.path, Judge.Request(execution_id=HUGE),
                               resend_every=10.0)
    assert not answer.accepted
    status = watch[EXECUTOR].wait(lambda s: s.subject.startswith("xxx"), after=start)
    assert len(status.message) < SHORT and len(status.subject) <= 80
    assert graph_client.spin_until(lambda: any(
        d.values[0].value.startswith("xxx") for d in diagnostics.get(EXECUTOR, [])), 30)
    assert all(len(d.message) < SHORT for d in diagnostics[EXECUTOR])
    assert all(len(s.message) < SHORT for s in watch[EXECUTOR].seen)


def test_the_world_refuses_a_demonstration_of_another_pbd_msgs_version(
        nodes, graph_client, watch, records):
    """DDS matches types by name: a node of an older pbd_msgs build (no ``scores``)."""
    from rclpy.serialization import serialize_message

    from pbd_msgs.msg import NodeStatus

    old = serialize_message(demonstration_msg("world-old", records[0]))[:-4]
    start = len(watch[WORLD].seen)
    graph_client.demo_pub.publish(old)          # rclpy publishes serialized bytes as they are
    status = watch[WORLD].wait(lambda s: "world-old" in s.message, after=start)
    assert status.level == NodeStatus.WARN, status.message
    assert "unreadable demonstration" in status.message, status.message
    assert nodes["world"].popen.poll() is None, nodes["world"].output()[-3000:]
