"""
Blocking steps for nodes that follow a protocol in a worker thread, retried until a deadline.

The instructor and the executor run their sequence (reset, place, finish, wait for the
model, ...) in a thread of their own while a multi-threaded executor spins the node, so a
step can block on a service response or on a topic without stalling callbacks. Every
wait has a bound, and running out of it raises :class:`ProtocolError` naming the step:
the bounds are generous limits on a stuck graph, not timing the protocol relies on.

Calls survive a server that restarts (issue 14). :func:`call` and :func:`run_goal` give a
request its id (the ``request_id`` field, when the request has one and it is empty: a
fresh :func:`new_request_id`; a caller that must repeat a request after its own restart
sets one itself) and send the very same request again, with backoff (:class:`Backoff`:
0.2 s doubling to 5 s) until the overall ``timeout``, while

- the server is absent (not started yet, or restarting),
- it vanished while the request was in flight (the answer can never come), or an
  attempt got no answer within ``attempt`` seconds,
- given the caller's ``node``: the number of servers of the service changed while the
  request was in flight. A killed server stays listed until its DDS lease runs out
  (seconds), so "vanished" alone misses a server that was killed and respawned at
  once; its successor appearing beside it (or the dead one leaving the list) says the
  request may have gone to a process that will never answer,
- it refused with ``busy`` true (ResetScene, PlaceBlock: "only for now", e.g. while an
  execution runs or a demonstration is in progress).

A server that answers the same ``request_id`` with its first answer (the world, the
observer) so carries a retried request out once. Any other answer, success or refusal,
is returned to the caller at once.

The clients come from the graph's names (:func:`service_client`): a client's name and
type are those of one :class:`pbd_tools.graph.Service`. A teacher (the scripted
instructor, the teaching console) calls the same five services in every round
(:func:`teaching_clients`).
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, NamedTuple
import uuid

from . import graph
from .interfaces import get_interface_class

FIRST_DELAY = 0.2     # seconds before the first retry
MAX_DELAY = 5.0       # the backoff doubles up to this
ATTEMPT = 30.0        # default bound on one attempt's wait for an answer
_POLL = 0.25          # how often an attempt checks that its server is still there


def service_client(node, service: graph.Service, callback_group=None):
    """Return a client on ``node`` of ``service``: its name, and its type imported."""
    return node.create_client(get_interface_class(service.type), service.name,
                              callback_group=callback_group)


class TeachingClients(NamedTuple):
    """The clients of a teacher's round: load a scene, place, finish, judge, answer."""

    reset: Any       # the world's reset_scene
    place: Any       # the world's place_block
    finish: Any      # the observer's finish
    judge: Any       # the executor's judge
    answer: Any      # the learner's answer_question


def teaching_clients(node, callback_group=None) -> TeachingClients:
    """Return the :class:`TeachingClients` of ``node`` (in ``callback_group``)."""
    return TeachingClients(*(service_client(node, service, callback_group) for service in (
        graph.WORLD_RESET, graph.WORLD_PLACE, graph.OBSERVER_FINISH, graph.JUDGE,
        graph.ANSWER_QUESTION)))


class ProtocolError(RuntimeError):
    """A protocol step that could not complete (service missing, no answer, no data)."""


def new_request_id() -> str:
    """Return a fresh request id (random, unique across processes and restarts)."""
    return uuid.uuid4().hex


class Backoff:
    """Delays between one request's attempts: ``first`` doubling to ``cap``, ``timeout`` in all."""

    def __init__(self, timeout: float, first: float = FIRST_DELAY, cap: float = MAX_DELAY):
        self.end = time.monotonic() + timeout
        self.delay, self.cap = first, cap
        self.retries = 0

    def remaining(self) -> float:
        """Seconds left before the deadline (0 once it passed)."""
        return max(0.0, self.end - time.monotonic())

    def wait(self) -> bool:
        """Sleep before the next attempt; False (without sleeping) once the deadline passed."""
        left = self.remaining()
        if left <= 0:
            return False
        time.sleep(min(self.delay, left))
        self.delay = min(self.delay * 2, self.cap)
        self.retries += 1
        return True


def _with_request_id(request) -> None:
    if hasattr(request, "request_id") and not request.request_id:
        request.request_id = new_request_id()


def _answer(future, done: threading.Event, ready: Callable[[], bool], timeout: float):
    """Wait for ``future``: its result, or None when the server vanished or ``timeout`` passed."""
    end = time.monotonic() + timeout
    while not done.wait(min(_POLL, max(0.0, end - time.monotonic()))):
        if time.monotonic() >= end or not ready():
            return None
    return future.result()


def _same_servers(node, service: str, ready: Callable[[], bool]) -> Callable[[], bool]:
    """
    Return a test that the servers of ``service`` are still there, and the same number.

    ``ready`` (the client's own test) alone without ``node``; see the module's docstring.
    """
    if node is None or not hasattr(node, "count_services"):   # rclpy before Jazzy has none
        return ready
    servers = node.count_services(service)
    return lambda: ready() and node.count_services(service) == servers


def call(client, request, what: str, timeout: float = 120.0, attempt: float = ATTEMPT,
         retry_busy: bool = True, node=None) -> Any:
    """
    Call a service and return its response, retried until ``timeout`` seconds (see above).

    ``attempt`` bounds the wait for one answer; ``retry_busy`` False returns a busy
    refusal at once (a person would rather read it than wait); ``node`` (the client's)
    lets an attempt end as soon as its server was replaced. Raises
    :class:`ProtocolError` when the deadline passes without an answer, or with the
    server still busy.
    """
    _with_request_id(request)
    backoff = Backoff(timeout)
    why = f"service {client.srv_name} is not available"
    while True:
        if client.service_is_ready():
            done = threading.Event()
            still_there = _same_servers(node, client.srv_name, client.service_is_ready)
            future = client.call_async(request)
            future.add_done_callback(lambda _: done.set())
            response = _answer(future, done, still_there,
                               min(attempt, max(backoff.remaining(), _POLL)))
            if response is None:
                client.remove_pending_request(future)
                why = f"no answer from {client.srv_name}"
            elif (retry_busy and getattr(response, "busy", False)
                  and not getattr(response, "success", True)):
                why = f"{client.srv_name} stayed busy: {response.message}"
            else:
                return response
        if not backoff.wait():
            raise ProtocolError(f"{what}: {why} (within {timeout:.0f} s, "
                                f"{backoff.retries} retries)")


def run_goal(client, name: str, goal, what: str, timeout: float = 120.0, feedback=None,
             resend: bool = True, attempt: float = ATTEMPT, node=None, accepted=None):
    """
    Send an action goal, wait for its end and return ``(status, result)``.

    ``client`` is an ActionClient of the action ``name`` (named in the errors).
    ``feedback(msg)`` gets each feedback message as it arrives. While the server is
    absent, the goal waits for it, with backoff until ``timeout``. With ``resend`` the
    same goal (so the same ``request_id``) is sent again when the server does not take it
    within ``attempt`` seconds or vanishes before the result (its restart answers a
    repeated request id with the first result). Without ``resend`` (a goal without a
    request id, which must not run twice) it is sent once, and its acceptance and result
    are awaited until ``timeout``. ``node`` (the client's) lets a resent goal's attempt
    end as soon as its server was replaced. ``accepted(handle)`` gets the goal's
    ``ClientGoalHandle`` once the server took it (to cancel it meanwhile; again for a
    resent goal). A rejected goal raises :class:`ProtocolError`; the status is an
    ``action_msgs/GoalStatus`` value.
    """
    _with_request_id(goal)
    backoff = Backoff(timeout)
    why = f"action {name} is not available"
    on_feedback = (lambda m: feedback(m.feedback)) if feedback else None
    while True:
        if client.server_is_ready():
            # An action's server is seen through its services (send_goal, get_result).
            ready = (_same_servers(node, f"{name}/_action/get_result", client.server_is_ready)
                     if resend else (lambda: True))
            handle = _future(client.send_goal_async(goal, feedback_callback=on_feedback),
                             ready,
                             min(attempt if resend else timeout, max(backoff.remaining(), _POLL)))
            if handle is None and not resend:
                raise ProtocolError(f"{what}: {name} did not take the goal within "
                                    f"{timeout:.0f} s")
            if handle is None:
                why = f"{name} did not take the goal"
            elif not handle.accepted:
                raise ProtocolError(f"{what}: {name} rejected the goal")
            else:
                if accepted is not None:
                    accepted(handle)
                response = _future(handle.get_result_async(), ready,
                                   max(backoff.remaining(), _POLL))
                if response is not None:
                    return response.status, response.result
                if not resend:
                    raise ProtocolError(f"{what}: no result from {name} within {timeout:.0f} s")
                why = f"no result from {name}"
        if not backoff.wait():
            raise ProtocolError(f"{what}: {why} (within {timeout:.0f} s, "
                                f"{backoff.retries} retries)")


def _future(future, ready: Callable[[], bool], timeout: float):
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return _answer(future, done, ready, timeout)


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
