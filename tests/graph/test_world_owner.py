"""
The world has one owner at a time, refuses conflicting orders, and answers a request once.

A real world node; the test plays executor, instructor and console over DDS.

Before, a reset during an execution was carried out (the execution then reported blocks
placed in a scene it never saw), a place meant for an earlier scene was carried out in the
new one, and re-placing a placed block silently moved it.
"""
from __future__ import annotations

import pytest

from conftest import node_command


@pytest.fixture(scope="module")
def world(module_spawn):
    child = module_spawn(node_command("pbd_sim", "world", image_width=0))
    child.wait_for_output("tabletop ready")
    return child


@pytest.fixture(scope="module")
def reports(ros_node):
    """Publish ExecutionReports and Demonstrations as the executor and observer would."""
    from pbd_msgs.msg import Demonstration, ExecutionReport
    from pbd_tools import graph
    from pbd_tools.qos import profile

    executions = ros_node.create_publisher(ExecutionReport, graph.EXECUTIONS.path,
                                           profile(graph.EXECUTIONS))
    demos = ros_node.create_publisher(Demonstration, graph.DEMONSTRATIONS.path,
                                      profile(graph.DEMONSTRATIONS))
    return (lambda execution_id: executions.publish(ExecutionReport(execution_id=execution_id)),
            lambda scene_id: demos.publish(Demonstration(demonstration_id=f"demo-{scene_id}",
                                                         scene_id=scene_id)))


def call(graph_client, srv_type, name: str, request):
    """Call a service; with a request id, resend every 10 s until answered (as callers will)."""
    return graph_client.call(srv_type, name, request, timeout=120 if request.request_id else 60,
                             resend_every=10 if request.request_id else None)


def reset(graph_client, seed=3, **fields):
    from pbd_msgs.srv import ResetScene
    return call(graph_client, ResetScene, "/pbd/world/reset_scene",
                ResetScene.Request(seed=seed, **fields))


def place(graph_client, block="b0", place_id="p0", **fields):
    from pbd_msgs.srv import PlaceBlock
    fields.setdefault("placed_by", "instructor")
    return call(graph_client, PlaceBlock, "/pbd/world/place_block",
                PlaceBlock.Request(block_id=block, place_id=place_id, **fields))


def pick_place(graph_client, block, place_id, **fields):
    from pbd_msgs.action import PickPlace
    from pbd_tools.action_client import ActionClient

    client = ActionClient(graph_client.node, PickPlace, "/pbd/world/pick_place")
    try:
        assert graph_client.spin_until(client.server_is_ready, 60), "no pick_place server"
        sent = client.send_goal_async(PickPlace.Goal(block_id=block, place_id=place_id,
                                                     placed_by="robot", **fields))
        assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
        result = sent.result().get_result_async()
        assert graph_client.spin_until(result.done, 120), "pick_place gave no result"
        return result.result().result
    finally:
        client.destroy()


def until(graph_client, attempt, what: str, timeout: float = 30.0):
    """Repeat ``attempt()`` until its answer succeeds (a topic is read later); return it."""
    answers = []

    def done():
        answers.append(attempt())
        return answers[-1].success
    assert graph_client.spin_until(done, timeout), f"{what}: {answers[-1].message}"
    return answers[-1]


def test_an_execution_owns_the_world_until_its_report(world, graph_client, reports):
    executed, _ = reports
    owned = reset(graph_client, requester="executor", request_id="exec-t1")
    assert owned.success, owned.message
    scene_id = owned.scene.scene_id
    busy = f"the robot is executing exec-t1 in scene {scene_id}; wait for its report"
    for refused in (reset(graph_client, requester="instructor"), reset(graph_client),
                    place(graph_client, requester="console"), place(graph_client)):
        assert not refused.success and refused.busy, refused.message
        assert busy in refused.message, refused.message
    goal = pick_place(graph_client, "b0", "p0")             # not the execution's goal
    assert not goal.success and not goal.moved and busy in goal.message, goal.message
    mine = pick_place(graph_client, "b1", owned.scene.places[1].id,
                      request_id="exec-t1/b1", scene_id=scene_id)
    assert mine.moved and mine.placement.block_id == "b1", mine.message
    by_service = place(graph_client, "b2", "p2", requester="executor", placed_by="robot")
    assert by_service.success and by_service.placement.block_id == "b2", by_service.message
    executed("exec-t1")
    after = until(graph_client, lambda: reset(graph_client, requester="console"),
                  "a reset once the execution reported")
    assert after.scene.scene_id != scene_id and world.popen.poll() is None


def test_a_new_execution_takes_over_and_a_reset_without_id_owns_nothing(world, graph_client,
                                                                        reports):
    executed, _ = reports
    first = reset(graph_client, requester="executor", request_id="exec-t2")
    second = reset(graph_client, requester="executor", request_id="exec-t3")
    assert first.success and second.success, (first.message, second.message)
    refused = reset(graph_client)
    assert refused.busy and "exec-t3" in refused.message, refused.message
    executed("exec-t2")                                     # the old one ends nothing
    assert reset(graph_client).busy
    executed("exec-t3")
    until(graph_client, lambda: reset(graph_client), "a reset once exec-t3 reported")
    # Today's executor: no requester, no request id -> no ownership, nothing refused.
    assert reset(graph_client, seed=4).success
    assert reset(graph_client, seed=5).success and place(graph_client).success


def test_the_executor_does_not_reset_under_a_demonstration(world, graph_client, reports):
    _, demonstrated = reports
    scene = reset(graph_client, seed=6).scene
    assert place(graph_client, "b0", "p1").success
    refused = reset(graph_client, requester="executor", request_id="exec-t4")
    assert not refused.success and refused.busy, refused.message
    assert f"a demonstration is in progress in scene {scene.scene_id}" in refused.message
    assert "placed: b0" in refused.message
    demonstrated(scene.scene_id)
    owned = until(graph_client,
                  lambda: reset(graph_client, requester="executor", request_id="exec-t4"),
                  "the executor's reset once the demonstration was published")
    assert owned.scene.scene_id != scene.scene_id
    reports[0]("exec-t4")
    until(graph_client, lambda: reset(graph_client), "a reset once exec-t4 reported")


def test_a_place_for_another_scene_or_a_placed_block_is_refused(world, graph_client):
    scene = reset(graph_client, seed=7).scene
    other = place(graph_client, scene_id="scene-seed7-old")
    assert not other.success and not other.busy
    assert f"meant for scene scene-seed7-old, the world shows {scene.scene_id}" in other.message
    goal = pick_place(graph_client, "b0", "p0", scene_id="scene-seed7-old")
    assert not goal.success and not goal.moved and "meant for scene" in goal.message
    assert place(graph_client, "b0", "p1", scene_id=scene.scene_id).success
    again = place(graph_client, "b0", "p2")
    assert not again.success and not again.busy
    assert again.message == "b0 is already on p1; reset the scene to place it again"
    assert world.popen.poll() is None


def test_a_request_id_is_answered_once(world, graph_client):
    first = reset(graph_client, seed=8, request_id="r-reset-1")
    again = reset(graph_client, seed=9, request_id="r-reset-1")
    assert first.success and again.scene == first.scene
    placed = place(graph_client, "b0", "p1", request_id="r-place-1")
    retried = place(graph_client, "b0", "p1", request_id="r-place-1")
    assert placed.success, placed.message
    assert (retried.success, retried.message, retried.placement) == \
        (placed.success, placed.message, placed.placement)
    goal = pick_place(graph_client, "b1", "p2", request_id="r-goal-1")
    goal_again = pick_place(graph_client, "b1", "p2", request_id="r-goal-1")
    assert goal.moved and goal_again.placement == goal.placement, goal.message
    # A new id is a new request: the block is placed already.
    assert "already on p1" in place(graph_client, "b0", "p1", request_id="r-place-2").message


def place_blocks(graph_client, blocks, places, **fields):
    """Send one place_blocks goal; (status, result, feedback)."""
    from pbd_msgs.action import PlaceBlocks
    from pbd_tools.action_client import ActionClient

    client = ActionClient(graph_client.node, PlaceBlocks, "/pbd/world/place_blocks")
    feedback: list = []
    try:
        assert graph_client.spin_until(client.server_is_ready, 60), "no place_blocks server"
        sent = client.send_goal_async(
            PlaceBlocks.Goal(block_ids=blocks, place_ids=places, placed_by="robot", **fields),
            feedback_callback=lambda m: feedback.append(m.feedback))
        assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
        result = sent.result().get_result_async()
        assert graph_client.spin_until(result.done, 120), "place_blocks gave no result"
        return result.result().status, result.result().result, feedback
    finally:
        client.destroy()


def test_place_blocks_makes_each_move_as_a_pick_place_goal_would(world, graph_client):
    from action_msgs.msg import GoalStatus

    scene = reset(graph_client, seed=11).scene
    blocks = [b.id for b in scene.blocks[:3]]
    places = [scene.places[i].id for i in range(3)]
    status, result, feedback = place_blocks(graph_client, blocks, places,
                                            request_id="r-plan-1", scene_id=scene.scene_id)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
    assert [(m.block_id, m.place_id, m.moved) for m in result.moves] == \
        [(b, q, True) for b, q in zip(blocks, places)]
    assert all(m.placement.block_id == m.block_id and m.placement.success for m in result.moves)
    # by hand: one "done" a move, in order, with the outcome the result gives
    assert [(f.index, f.total, f.phase) for f in feedback] == [(i, 3, "done") for i in (1, 2, 3)]
    assert [f.outcome for f in feedback] == list(result.moves)
    # each move is the pick_place goal "<request_id>/<block>": answered again, not redone
    single = pick_place(graph_client, blocks[1], places[1], request_id=f"r-plan-1/{blocks[1]}")
    assert single.moved and single.placement == result.moves[1].placement
    status, again, _ = place_blocks(graph_client, blocks, places, request_id="r-plan-1")
    assert status == GoalStatus.STATUS_SUCCEEDED and list(again.moves) == list(result.moves)
    # a move of its own is refused as pick_place refuses it, and the others go on
    rest = [b.id for b in scene.blocks[2:]]
    status, mixed, _ = place_blocks(graph_client, rest, [scene.places[3].id] * len(rest))
    assert status == GoalStatus.STATUS_ABORTED and not mixed.success
    assert not mixed.moves[0].moved and "already on" in mixed.moves[0].message
    assert all(m.moved for m in mixed.moves[1:]), [m.message for m in mixed.moves]
    assert world.popen.poll() is None


def test_place_blocks_refuses_a_goal_without_a_place_per_block_and_moves_nothing(
        world, graph_client):
    from action_msgs.msg import GoalStatus

    scene = reset(graph_client, seed=12).scene
    status, result, feedback = place_blocks(graph_client, ["b0", "b1"], [scene.places[0].id])
    assert status == GoalStatus.STATUS_ABORTED and not result.moves and not feedback
    assert "2 block ids, 1 place ids" in result.message
    assert "one place per block" in result.message
    assert place(graph_client, "b0", scene.places[0].id).success   # b0 was not moved
    assert world.popen.poll() is None
