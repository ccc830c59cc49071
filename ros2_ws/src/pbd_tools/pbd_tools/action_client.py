"""
An rclpy ``ActionClient`` that never loses a response (ros2/rclpy#1123).

rclpy 7.1.6 (Jazzy's wheels here) sends a goal, cancel or result request first and
registers the request's sequence number afterwards. Under a multi-threaded executor,
another thread can take the server's response in between; the client does not know the
number yet, logs "Ignoring unexpected goal response" and the future never completes: a
goal that the server accepted looks unanswered. Seen here under load: the executor's
``pick_place`` goal "did not take the goal within 120 s" while the world was idle.

The fix upstream (ros2/rclpy#1308, backported in #1517 and #1519) holds one lock around
sending and registering a request, and around handling a response. This subclass does
the same from outside, so the project's clients are safe on any rclpy of Jazzy, fixed or
not. Use it wherever a client is spun by a multi-threaded executor.
"""
from __future__ import annotations

import threading

from rclpy.action import ActionClient as _RclpyActionClient


class ActionClient(_RclpyActionClient):
    """``rclpy.action.ActionClient`` with requests and responses handled under one lock."""

    def __init__(self, *args, **kwargs):
        # Reentrant: a feedback callback, run while a response is handled, may send.
        self._request_lock = threading.RLock()
        super().__init__(*args, **kwargs)

    def send_goal_async(self, goal, feedback_callback=None, goal_uuid=None):
        """Send a goal (see rclpy), registered before any response can be handled."""
        with self._request_lock:
            return super().send_goal_async(goal, feedback_callback, goal_uuid)

    def _cancel_goal_async(self, goal_handle):
        with self._request_lock:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle):
        with self._request_lock:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data):
        """Handle taken responses and feedback, never between a send and its registration."""
        with self._request_lock:
            return await super().execute(taken_data)
