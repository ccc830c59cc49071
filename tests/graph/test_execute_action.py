"""
The executor's ``execute_model`` action, driven from a raw rclpy ``ActionClient``.

World (at half real-time pace, ``speed:=0.5``: a block takes seconds, so a
cancel sent at the first feedback comes while the execution runs), executor
(``auto_execute:=false``, with the arm) and an ``exact`` learner run as processes; the
test sends the learner one demonstration and then drives the action with
nothing but rclpy and the generated pbd_msgs types: one goal runs to its end with
feedback for every block; a second goal is canceled at its first feedback and stops
after the current block, with the world consistent (every block done so far rests where
the feedback said, and only those blocks were moved; the world takes the next reset).
Bad goals (an unknown revision) are refused with the reason, and nothing moves.
The same from the shell: ``pbd execute`` prints the progress as it arrives, ``pbd cancel``
stops it; an unknown revision, and a cancel with nothing running, are refused.

The demonstration is set up with the test helpers; the action's client side uses no
project code.
"""
from __future__ import annotations

import subprocess

import pytest

from conftest import demonstration_msg, node_command, task_records


@pytest.fixture(scope="module")
def graph_with_model(module_spawn, graph_client, tmp_path_factory):
    """World, executor and learner running, and the model of one demonstration."""
    from pbd_msgs.msg import Placement

    placements: list = []
    graph_client.node.create_subscription(
        Placement, "/pbd/placements", placements.append, 100)
    world = module_spawn(node_command("pbd_sim", "world", speed=0.5))
    executor = module_spawn(node_command("pbd_sim", "executor", auto_execute=False))
    learner = module_spawn(node_command(
        "pbd_learner", "learner", database=tmp_path_factory.mktemp("db") / "demos.sqlite3",
        fresh_start=True, strategy="exact"))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")
    graph_client.demo_pub.publish(demonstration_msg("a-demo-1", task_records(1, seed=5)[0]))
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "a-demo-1")
    executor.wait_for_output(f"model {model.revision} received", timeout=60)
    return model, world, placements


def _raw_client(node):
    """Make a plain rclpy action client of /pbd/execute_model."""
    from rclpy.action import ActionClient

    from pbd_msgs.action import ExecuteModel

    return ActionClient(node, ExecuteModel, "/pbd/execute_model")


def _send(client, spin_until, revision: int, feedback: list):
    from pbd_msgs.action import ExecuteModel

    assert spin_until(client.server_is_ready, 60), "no execute_model server"
    future = client.send_goal_async(ExecuteModel.Goal(revision=revision),
                                    feedback_callback=lambda m: feedback.append(m.feedback))
    assert spin_until(future.done, 60), "the goal was not answered"
    handle = future.result()
    assert handle.accepted
    return handle


def _reset_once_free(graph_client, seed: int, timeout: float = 60.0):
    """
    Reset the world's scene once no execution owns it; the ResetScene response.

    The world lets an execution go when it hears its report on /pbd/executions, which
    may come after the action's result has reached this test: a reset refused meanwhile
    (it changes nothing) is sent again, for up to ``timeout`` seconds (the world's lease
    of an execution without its report is 600 s, so this does not wait that out).
    """
    import time

    from pbd_msgs.srv import ResetScene

    end = time.monotonic() + timeout
    while True:
        reset = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                                  ResetScene.Request(seed=seed))
        if reset.success or "the robot is executing" not in reset.message \
                or time.monotonic() > end:
            return reset
        graph_client.spin_until(lambda: False, 0.2)


def _result(handle, spin_until, timeout: float = 600):
    future = handle.get_result_async()
    assert spin_until(future.done, timeout), "no result"
    return future.result()


def test_feedback_for_every_block_and_cancel_after_the_current_block(
        graph_with_model, graph_client):
    from action_msgs.msg import GoalStatus

    model, world, placements = graph_with_model
    spin_until = graph_client.spin_until
    client = _raw_client(graph_client.node)

    # Bad input: a revision never published is refused with the reason; nothing moves.
    refused = _result(_send(client, spin_until, model.revision + 50, []), spin_until, 60)
    assert refused.status == GoalStatus.STATUS_ABORTED
    assert f"no model with revision {model.revision + 50}" in refused.result.report.message
    assert not refused.result.report.execution_id and not placements

    # A whole execution: phases while the arm works, "done" once for every block, in order.
    feedback: list = []
    whole = _result(_send(client, spin_until, model.revision, feedback), spin_until)
    assert whole.status == GoalStatus.STATUS_SUCCEEDED, whole.result.report.message
    report = whole.result.report
    n = len(report.placements)
    assert n == 5 and report.model_revision == model.revision
    done = [f for f in feedback if f.phase == "done"]
    assert [(f.index, f.total, f.block_id) for f in done] == \
        [(i, n, p.block_id) for i, p in enumerate(report.placements, 1)]
    assert [f.placement.place_id for f in done] == [p.place_id for p in report.placements]
    moved = [p for p in report.placements if p.moved]
    assert moved, report.message
    for p in moved:   # the arm's phases came as feedback for every block it carried
        phases = [f.phase for f in feedback if f.block_id == p.block_id and f.phase != "done"]
        assert phases == ["approach", "grasp", "carry", "release"], (p.block_id, phases)
    assert spin_until(lambda: len(placements) == len(moved), 30)

    # Cancel at the first feedback: the execution stops after that block.
    placements.clear()
    feedback = []
    handle = _send(client, spin_until, 0, feedback)
    assert spin_until(lambda: feedback, 120), "no feedback"
    cancel = handle.cancel_goal_async()
    assert spin_until(cancel.done, 30) and cancel.result().goals_canceling
    stopped = _result(handle, spin_until)
    assert stopped.status == GoalStatus.STATUS_CANCELED, stopped.result.report.message
    report = stopped.result.report
    done = [f for f in feedback if f.phase == "done"]
    assert 1 <= len(done) < 5, [f.phase for f in feedback]
    assert len(report.placements) == len(done) and not report.success
    assert report.message.startswith(f"canceled after {len(done)}/5 blocks"), report.message
    assert {f.index for f in feedback} == set(range(1, len(done) + 1))   # nothing after
    # The world: exactly the blocks done were moved, each rests where the feedback said.
    carried = {f.block_id: f.final_pose for f in done if f.placement.moved}
    assert spin_until(lambda: len(placements) >= len(carried), 30)
    assert sorted(p.block_id for p in placements) == sorted(carried)
    for p in placements:
        assert p.success and p.scene_id == report.scene_id
        assert p.final_pose == carried[p.block_id]
    # ... and it takes the next reset.
    reset = _reset_once_free(graph_client, 3)
    assert reset.success, reset.message
    assert world.popen.poll() is None


def test_pbd_execute_prints_progress_and_pbd_cancel_stops_it(graph_with_model, spawn, pbd_exe):
    model, world, _ = graph_with_model

    def pbd(*args):
        return subprocess.run([pbd_exe, *args], capture_output=True, text=True, timeout=600)

    idle = pbd("cancel")
    assert idle.returncode == 1, idle
    assert "nothing to cancel: no execution is running" in idle.stderr, idle
    unknown = pbd("execute", "--revision", str(model.revision + 50))
    assert unknown.returncode == 1, unknown
    assert f"no model with revision {model.revision + 50} (known: " in unknown.stderr

    whole = pbd("execute", "--revision", str(model.revision))
    assert whole.returncode == 0, whole
    lines = whole.stdout.splitlines()
    assert [line.split("]")[0] for line in lines if ": done" in line] == \
        [f"[{i}/5" for i in range(1, 6)], whole.stdout
    assert lines[-1].startswith("exec-") and f"(model {model.revision}, " in lines[-1] \
        and "/5 blocks placed" in lines[-1], whole.stdout

    running = spawn([pbd_exe, "execute"])
    running.wait_for_output("[1/5]", timeout=300)
    stop = pbd("cancel")
    assert stop.returncode == 0 and "canceling 1 execution" in stop.stdout, stop
    assert running.wait(300) == 1
    out = running.output()
    assert "canceled after " in out and "[5/5]" not in out, out
    assert world.popen.poll() is None


@pytest.mark.parametrize("cancel_at, placed", [("approach", False), ("carry", True)])
def test_pick_place_cancels_at_a_safe_point(graph_with_model, graph_client, cancel_at, placed):
    """
    Canceled while approaching: stopped before the grasp; while carrying: released.

    Canceled while approaching: stopped before the grasp, the block untouched and no
    placement published. Canceled while carrying: the block is held, so the move runs to
    the release; the goal ends canceled with the placement.
    """
    from action_msgs.msg import GoalStatus
    from rclpy.action import ActionClient

    from pbd_msgs.action import PickPlace
    from pbd_msgs.srv import ResetScene

    _, world, placements = graph_with_model
    spin_until = graph_client.spin_until
    reset = _reset_once_free(graph_client, 11)   # after the execution the last test canceled
    assert reset.success, reset.message
    scene = reset.scene
    block, place = scene.blocks[0].id, scene.places[0].id
    placements.clear()
    client = ActionClient(graph_client.node, PickPlace, "/pbd/world/pick_place")
    assert spin_until(client.server_is_ready, 60), "no pick_place server"
    phases: list = []
    sent = client.send_goal_async(
        PickPlace.Goal(block_id=block, place_id=place, placed_by="robot", use_arm=True),
        feedback_callback=lambda m: phases.append(m.feedback.phase))
    assert spin_until(sent.done, 60) and sent.result().accepted
    handle = sent.result()
    assert spin_until(lambda: cancel_at in phases, 60), phases
    cancel = handle.cancel_goal_async()
    assert spin_until(cancel.done, 30)
    end = _result(handle, spin_until, 120)
    assert end.status == GoalStatus.STATUS_CANCELED, end.result.message
    assert end.result.success == placed, end.result.message
    if placed:
        # Feedback is volatile, and the world's feedback writer matches this test's new
        # client asynchronously: the goal can reach the world first, so the first phase
        # may be sent before the match and not arrive (seen once, in a fresh clone's run).
        # What follows the cancel is the claim: every phase from the grasp to the release.
        assert phases in (["approach", "grasp", "carry", "release"],
                          ["grasp", "carry", "release"]), phases
        assert end.result.placement.block_id == block and end.result.placement.success
        assert spin_until(lambda: placements, 30) and placements[0] == end.result.placement
    else:
        assert phases == ["approach", "grasp"]
        assert "was not moved" in end.result.message and not end.result.placement.block_id
        spin_until(lambda: placements, 1.0)   # a placement wrongly published would arrive
        assert not placements
    reset = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(seed=12))
    assert reset.success and world.popen.poll() is None


def test_pick_place_refuses_an_unknown_block_and_moves_nothing(graph_with_model, graph_client):
    from action_msgs.msg import GoalStatus
    from rclpy.action import ActionClient

    from pbd_msgs.action import PickPlace

    _, world, placements = graph_with_model
    # a scene of its own: the module's graph has none before an execution, and this test
    # may run first (or alone, on an xdist worker of its own)
    assert _reset_once_free(graph_client, seed=13).success
    placements.clear()
    client = ActionClient(graph_client.node, PickPlace, "/pbd/world/pick_place")
    assert graph_client.spin_until(client.server_is_ready, 60)
    sent = client.send_goal_async(PickPlace.Goal(block_id="b9", place_id="p0",
                                                 placed_by="robot", use_arm=True))
    assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
    end = _result(sent.result(), graph_client.spin_until, 60)
    assert end.status == GoalStatus.STATUS_ABORTED and not end.result.success
    assert "has no block 'b9'" in end.result.message, end.result.message
    graph_client.spin_until(lambda: placements, 1.0)   # a placement wrongly published would arrive
    assert not placements and world.popen.poll() is None
