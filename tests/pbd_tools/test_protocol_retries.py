"""
pbd_tools.protocol retries a call until its server is there and no longer busy.

The client begins before the server exists (a peer process started afterwards, or the
real world node), and the call succeeds once the server answers; a busy refusal is
retried with the same request id.
"""
from __future__ import annotations

from pathlib import Path
import re
import threading

PEERS = Path(__file__).resolve().parents[1] / "peers"
REPO = PEERS.parents[1]


def _in_thread(function):
    """Run ``function()`` in a thread; return a dict that gets its ``result`` or ``error``."""
    out: dict = {}

    def run():
        try:
            out["result"] = function()
        except Exception as err:   # noqa: BLE001 (handed to the test, which fails with it)
            out["error"] = err
    threading.Thread(target=run, daemon=True).start()
    return out


def test_a_call_retries_until_its_late_server_answers_and_is_not_busy(spawn, ros_node):
    from pbd_msgs.srv import ResetScene
    from pbd_tools.protocol import call

    name = "/retry_test/reset_scene"
    client = ros_node.create_client(ResetScene, name)
    out = _in_thread(lambda: call(client, ResetScene.Request(seed=3, requester="executor"),
                                  "reset", timeout=120))
    assert not client.service_is_ready()     # the call began before its server
    server = spawn.python(PEERS / "busy_reset_server.py", name, "2")
    assert ros_node.spin_until(lambda: out, 120), server.output()
    assert "error" not in out, out
    assert out["result"].success and out["result"].message == "scene loaded"
    seen = re.findall(r"^request (\S+) executor (busy|done)$", server.output(), re.M)
    assert [state for _, state in seen] == ["busy", "busy", "done"], server.output()
    assert len({request_id for request_id, _ in seen}) == 1 and seen[0][0]   # one request


def _through_a_dying_server(spawn, ros_node, name: str, seed: int, **call_args):
    """
    Call a server that dies at the request, start its successor; return the request ids.

    The dead server exits without a word to DDS (``os._exit``, as under SIGKILL). Returns
    (the id the dead one got, the ids the successor answered) once the call returned.
    """
    from pbd_msgs.srv import ResetScene
    from pbd_tools.protocol import call

    dying = spawn.python(PEERS / "busy_reset_server.py", name, "0", "--die")
    dying.wait_for_output("ready")
    client = ros_node.create_client(ResetScene, name)
    assert ros_node.spin_until(client.service_is_ready, 60)
    out = _in_thread(lambda: call(client, ResetScene.Request(seed=seed, requester="instructor"),
                                  "reset", **call_args))
    assert dying.popen.wait(60) == 0 and not out   # got the request, never answered
    second = spawn.python(PEERS / "busy_reset_server.py", name, "0")
    assert ros_node.spin_until(lambda: out, 120), second.output()
    assert "error" not in out, out
    assert out["result"].success
    died = re.findall(r"^request (\S+) instructor dies$", dying.output(), re.M)
    done = re.findall(r"^request (\S+) instructor done$", second.output(), re.M)
    return died, done


def test_a_call_whose_server_dies_before_answering_is_sent_again_to_the_next(spawn, ros_node):
    # attempt=5: the answer lost with its server is given up after 5 s, not the default 30
    died, done = _through_a_dying_server(spawn, ros_node, "/retry_test/reset_scene_dies", 4,
                                         timeout=120, attempt=5)
    assert died and done == died    # the same request, sent again


def test_a_server_killed_and_replaced_mid_call_gets_the_request_again_at_once(spawn, ros_node):
    # The dead server stays listed until its lease runs out, and its successor comes up
    # beside it: the service never looks absent. ``attempt`` is far beyond the test's
    # bound, so only the change in the number of servers can make the call send again.
    died, done = _through_a_dying_server(spawn, ros_node, "/retry_test/reset_scene_replaced",
                                         5, timeout=3600, attempt=3600, node=ros_node)
    assert died and done == died


def test_a_busy_refusal_is_returned_at_once_without_retry_busy(spawn, ros_node):
    from pbd_msgs.srv import ResetScene
    from pbd_tools.protocol import call

    # Busy for good: a call that retried busy refusals would end in an error at its
    # timeout. (Busy only once would pass by luck when DDS drops the first response, as
    # it can for a client that has just matched its server: the call sends again and
    # gets a success.)
    name = "/retry_test/reset_scene_busy"
    server = spawn.python(PEERS / "busy_reset_server.py", name, "1000000")
    server.wait_for_output("ready")
    client = ros_node.create_client(ResetScene, name)
    out = _in_thread(lambda: call(client, ResetScene.Request(seed=3), "reset", timeout=90,
                                  retry_busy=False))
    assert ros_node.spin_until(lambda: out, 120), server.output()
    assert "error" not in out, (out, server.output())
    assert out["result"].busy and not out["result"].success


def test_a_goal_waits_for_its_late_action_server(spawn, ros_node):
    """The world's pick_place, sent before the world runs: answered once it is up."""
    from action_msgs.msg import GoalStatus
    from pbd_msgs.action import PickPlace
    from pbd_tools import graph
    from pbd_tools.action_client import ActionClient
    from pbd_tools.protocol import run_goal

    client = ActionClient(ros_node, PickPlace, graph.PICK_PLACE.path)
    goal = PickPlace.Goal(block_id="b0", place_id="p0", placed_by="robot")
    out = _in_thread(lambda: run_goal(client, graph.PICK_PLACE.path, goal, "place b0",
                                      timeout=120))
    assert not client.server_is_ready()
    world = REPO / "ros2_ws" / "install" / "pbd_sim" / "lib" / "pbd_sim" / "world"
    spawn([world, "--ros-args", "-r", "__ns:=/pbd", "-p", "image_width:=0"])
    assert ros_node.spin_until(lambda: out, 120)
    assert "error" not in out, out
    status, result = out["result"]
    # No scene is loaded: the world's answer, which the goal got once it was up.
    assert status == GoalStatus.STATUS_ABORTED and "no scene loaded" in result.message
    assert goal.request_id     # the goal got a request id, the same for every attempt


def test_deadline_names_the_missing_service(ros_node):
    from pbd_msgs.srv import ResetScene
    from pbd_tools.protocol import call, ProtocolError

    client = ros_node.create_client(ResetScene, "/retry_test/nobody")
    out = _in_thread(lambda: call(client, ResetScene.Request(), "reset", timeout=1.5))
    assert ros_node.spin_until(lambda: out, 30)
    assert isinstance(out.get("error"), ProtocolError), out
    assert "/retry_test/nobody is not available" in str(out["error"])
    assert "retries" in str(out["error"])
