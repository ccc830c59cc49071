"""
A world with a session survives SIGKILL; an execution's lease runs out.

After SIGKILL: the same scene (same id, same stamp), its blocks still placed, earlier
request ids answered as before, and the ownership of an execution kept (a real world
node in a private ROS_HOME). Also: an execution's lease runs out.
"""
from __future__ import annotations

import os
import signal

from conftest import node_command
from test_world_owner import place, reset, until


def start_world(spawn, tmp_path, **params):
    env = dict(os.environ, ROS_HOME=str(tmp_path / "ros_home"))
    child = spawn(node_command("pbd_sim", "world", image_width=0, **params), env=env)
    child.wait_for_output("tabletop ready", 60)
    return child


def kill(child) -> None:
    child.send_signal(signal.SIGKILL)
    assert child.wait(30) == -signal.SIGKILL


def test_a_killed_world_comes_back_with_its_scene_and_placements(spawn, tmp_path, graph_client,
                                                                 ros_node):
    from pbd_msgs.msg import Placement, Scene
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.nodes.scene_msgs import scene_from_msg
    from pbd_tools import graph
    from pbd_tools.qos import profile

    world = start_world(spawn, tmp_path, session="s1")
    loaded = reset(graph_client, seed=3, request_id="reset-1")
    assert loaded.success, loaded.message
    plan = demonstrate(scene_from_msg(loaded.scene), PAPER_TASK)
    (b0, q0), (b1, q1), (b2, q2) = list(plan.items())[:3]
    first = place(graph_client, b0, q0, request_id="place-1")
    second = place(graph_client, b1, q1, request_id="place-2")
    assert first.success and second.success, (first.message, second.message)
    kill(world)

    scenes, placements = [], []
    ros_node.create_subscription(Scene, graph.SCENE.path, scenes.append, profile(graph.SCENE))
    ros_node.create_subscription(Placement, graph.PLACEMENTS.path, placements.append,
                                 profile(graph.PLACEMENTS, 50))
    world = start_world(spawn, tmp_path, session="s1")
    assert "restored the saved world" in world.output()
    assert graph_client.spin_until(lambda: scenes, 30), "no scene after the restart"
    assert scenes[-1] == loaded.scene        # same id, same stamp: the same load
    # A reader that connects to the new world is sent the placements made before.
    assert graph_client.spin_until(lambda: len(placements) >= 2, 30), placements
    assert [p.block_id for p in placements[:2]] == [b0, b1]
    assert placements[0] == first.placement and placements[1] == second.placement

    retried = place(graph_client, b0, q0, request_id="place-1")
    assert (retried.success, retried.message, retried.placement) == \
        (first.success, first.message, first.placement)
    assert place(graph_client, b1, q2, request_id="place-2b").message == \
        f"{b1} is already on {q1}; reset the scene to place it again"
    third = place(graph_client, b2, q2, request_id="place-3")
    assert third.success and third.placement.scene_id == loaded.scene.scene_id, third.message
    assert reset(graph_client, seed=3, request_id="reset-1").scene == loaded.scene
    fresh = reset(graph_client, seed=3, request_id="reset-2")
    assert fresh.success and fresh.scene.scene_id != loaded.scene.scene_id
    # The same run token, the reset counter carried on: ids stay unique.
    assert fresh.scene.scene_id.rsplit("-", 1)[0] == loaded.scene.scene_id.rsplit("-", 1)[0]
    assert world.popen.poll() is None


def test_an_execution_still_owns_a_restarted_world_and_its_lease_runs_out(
        spawn, tmp_path, graph_client):
    world = start_world(spawn, tmp_path, session="s2", execution_lease=20.0)
    assert reset(graph_client, requester="executor", request_id="exec-r1").success
    kill(world)
    world = start_world(spawn, tmp_path, session="s2", execution_lease=20.0)
    refused = reset(graph_client, requester="console", request_id="console-1")
    assert refused.busy and "executing exec-r1" in refused.message, refused.message
    until(graph_client, lambda: reset(graph_client, requester="console"),
          "a reset once the lease ran out", timeout=90)
    assert world.popen.poll() is None


def test_a_broken_state_file_is_reported_and_the_world_starts_empty(spawn, tmp_path,
                                                                    graph_client):
    home = tmp_path / "ros_home"
    saved = home / "pbd" / "sessions" / "s3" / "world.json"
    saved.parent.mkdir(parents=True)
    saved.write_text('{"token": "abc123", "scene": {"scene_id": 5}}')
    world = start_world(spawn, tmp_path, session="s3")
    assert "could not restore the saved world (KeyError" in world.output()
    assert "starting empty" in world.output()
    loaded = reset(graph_client, seed=2, request_id="after-broken")
    assert loaded.success, loaded.message
    assert "-abc123-" not in loaded.scene.scene_id     # nothing of the broken file is used
    assert world.popen.poll() is None
