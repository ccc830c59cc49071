"""
pbd_tools.action_client: a goal's response is never lost (ros2/rclpy#1123).

The race is made certain instead of rare: the client's handle is wrapped so that every
request, once sent, waits 0.3 s before rclpy registers its sequence number. The server
(another node, its own executor) answers well within that time, and the client's
four-thread executor takes the response at once. rclpy 7.1.6's own ActionClient then
ignores the response ("Ignoring unexpected goal response") and the goal future never
completes; ours holds the response until the request is registered, so the goal is
accepted, its result arrives, and a cancel of a second goal is answered too.
"""
from __future__ import annotations

import threading
import time

import pytest

pytestmark = pytest.mark.dds   # two nodes in this process, over DDS


class _SlowToRegister:
    """The rcl action client handle, pausing after each request is sent."""

    def __init__(self, handle, pause: float):
        self._handle, self._pause = handle, pause

    def __getattr__(self, name):
        return getattr(self._handle, name)

    def _sent(self, send, request):
        number = send(request)
        time.sleep(self._pause)   # the server's response arrives meanwhile
        return number

    def send_goal_request(self, request):
        return self._sent(self._handle.send_goal_request, request)

    def send_cancel_request(self, request):
        return self._sent(self._handle.send_cancel_request, request)

    def send_result_request(self, request):
        return self._sent(self._handle.send_result_request, request)


@pytest.fixture
def nodes():
    import rclpy
    from rclpy.action import ActionServer, CancelResponse
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.executors import MultiThreadedExecutor

    from pbd_msgs.action import PickPlace

    rclpy.init()
    release = threading.Event()

    def serve(goal_handle):
        # the second goal runs until it is canceled (or the test ends)
        while goal_handle.request.block_id == "held" and not goal_handle.is_cancel_requested:
            if release.wait(0.05):
                break
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.succeed()
        return PickPlace.Result(success=True, message=f"moved {goal_handle.request.block_id}")

    server_node = rclpy.create_node("race_server")
    ActionServer(server_node, PickPlace, "race_pick_place", serve,
                 callback_group=ReentrantCallbackGroup(),
                 cancel_callback=lambda goal: CancelResponse.ACCEPT)
    server_exec = MultiThreadedExecutor(num_threads=2)   # one serves, one takes the cancel
    server_exec.add_node(server_node)
    client_node = rclpy.create_node("race_client")
    client_exec = MultiThreadedExecutor(num_threads=4)
    client_exec.add_node(client_node)
    threads = [threading.Thread(target=e.spin, daemon=True) for e in (server_exec, client_exec)]
    for t in threads:
        t.start()
    yield client_node
    release.set()
    client_exec.shutdown()
    server_exec.shutdown()
    client_node.destroy_node()
    server_node.destroy_node()
    rclpy.shutdown()


def _done(future, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        time.sleep(0.01)
    return future.done()


def test_responses_that_overtake_their_registration_are_kept(nodes):
    from rclpy.callback_groups import ReentrantCallbackGroup

    from pbd_msgs.action import PickPlace
    from pbd_tools.action_client import ActionClient

    client = ActionClient(nodes, PickPlace, "race_pick_place",
                          callback_group=ReentrantCallbackGroup())
    client._client_handle = _SlowToRegister(client._client_handle, 0.3)
    assert client.wait_for_server(timeout_sec=30)

    sent = client.send_goal_async(PickPlace.Goal(block_id="b0", place_id="p1"))
    assert _done(sent, 30), "the goal response was lost"
    handle = sent.result()
    assert handle.accepted
    result = handle.get_result_async()
    assert _done(result, 30), "the result response was lost"
    assert result.result().result.message == "moved b0"

    held = client.send_goal_async(PickPlace.Goal(block_id="held", place_id="p1"))
    assert _done(held, 30) and held.result().accepted
    cancel = held.result().cancel_goal_async()
    assert _done(cancel, 30), "the cancel response was lost"
    assert cancel.result().goals_canceling
    end = held.result().get_result_async()
    assert _done(end, 30) and end.result().result.message == "moved held"
