"""
Blocking steps for nodes that follow a protocol in a worker thread.

The instructor and the executor run their sequence (reset, place, finish, wait for the
model, ...) in a thread of their own while a multi-threaded executor spins the node, so a
step can block on a service response or on a topic without stalling callbacks. Every
wait has a bound, and running out of it raises :class:`ProtocolError` naming the step:
the bounds are generous limits on a stuck graph, not timing the protocol relies on.
"""
from __future__ import annotations

import threading
from typing import Any, Callable


class ProtocolError(RuntimeError):
    """A protocol step that could not complete (service missing, no answer, no data)."""


def call(client, request, what: str, timeout: float = 120.0) -> Any:
    """Call a service and return its response, waiting at most ``timeout`` seconds."""
    if not client.wait_for_service(timeout_sec=timeout):
        raise ProtocolError(f"{what}: service {client.srv_name} is not available")
    done = threading.Event()
    future = client.call_async(request)
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout):
        client.remove_pending_request(future)
        raise ProtocolError(f"{what}: no answer from {client.srv_name} within {timeout:.0f} s")
    return future.result()


def run_goal(client, name: str, goal, what: str, timeout: float = 120.0, feedback=None):
    """
    Send an action goal, wait for its end and return ``(status, result)``.

    ``client`` is an ActionClient of the action ``name`` (named in the errors).

    ``feedback(msg)`` gets each feedback message as it arrives; each wait (the server,
    the goal's acceptance, its result) is bounded by ``timeout`` seconds. A rejected goal
    raises :class:`ProtocolError`; the status is an ``action_msgs/GoalStatus`` value.
    """
    if not client.wait_for_server(timeout_sec=timeout):
        raise ProtocolError(f"{what}: action {name} is not available")
    handle = _wait(client.send_goal_async(
        goal, feedback_callback=(lambda m: feedback(m.feedback)) if feedback else None),
        what, f"{name} did not take the goal", timeout)
    if not handle.accepted:
        raise ProtocolError(f"{what}: {name} rejected the goal")
    response = _wait(handle.get_result_async(), what, f"no result from {name}", timeout)
    return response.status, response.result


def _wait(future, what: str, silence: str, timeout: float):
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout):
        raise ProtocolError(f"{what}: {silence} within {timeout:.0f} s")
    return future.result()


class Latest:
    """The newest value of a topic, with a blocking wait for one that satisfies a test."""

    def __init__(self):
        self._cond = threading.Condition()
        self.value = None

    def set(self, value) -> None:  # noqa: A003 (a method name, as threading.Event.set)
        """Store a new value (the subscription callback)."""
        with self._cond:
            self.value = value
            self._cond.notify_all()

    def wait_for(self, test: Callable[[Any], bool], what: str, timeout: float = 120.0) -> Any:
        """Block until the newest value passes ``test``; return it."""
        with self._cond:
            if not self._cond.wait_for(lambda: self.value is not None and test(self.value),
                                       timeout):
                raise ProtocolError(f"{what}: nothing arrived within {timeout:.0f} s")
            return self.value
