"""
Helpers that the ``pbd`` commands share.

This is the only module commands import from each other's package; a command never imports another
command.

- :func:`cli_node`: the short-lived hidden node of one command-line invocation;
- :func:`call_service`, :func:`call_once`, :func:`add_wait_arguments`: one service call
  with bounded waits and clear errors;
- :func:`run_action`, :func:`cancel_all_goals`: one action goal to its end with its
  feedback as it arrives (Ctrl-C cancels it), and cancelling whatever goal an action
  server runs;
- :func:`latest_message`: the newest sample of a latched topic;
- :func:`add_discovery_arguments`, :func:`is_hidden`: reading the graph as ``ros2 node
  list`` does;
- :func:`find_launch_file`: a launch file in a package's share folder, as ``ros2 launch``
  finds it.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path
import sys

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from .. import graph
from ..discovery import DEFAULT_QUIET, DEFAULT_SPIN_TIME, wait_until
from ..launch_file import find_package_share
from ..spin import shutdown_context
from ..usage import UsageError  # noqa: F401  (re-exported: commands import it from here)


class ServiceUnavailable(RuntimeError):
    """The service did not appear, or did not answer, in time."""


# ------------------------------------------------------------------------- the node

@contextlib.contextmanager
def cli_node(purpose: str, *, own_signals: bool = False):
    """
    Yield a node ``_pbd_<purpose>_<pid>`` in the graph's namespace, in rclpy's default context.

    The leading underscore makes it a hidden node, which ``pbd nodes`` (like
    ``ros2 node list``) leaves out. With ``own_signals`` rclpy installs no signal
    handlers, for commands that handle SIGINT/SIGTERM themselves (see
    :mod:`pbd_tools.stop_signal`). One command is one process with one node, so the
    default context (and with it ``rclpy.spin_once``'s global executor) is the right
    one; it is shut down on exit, whatever happened.
    """
    options = SignalHandlerOptions.NO if own_signals else SignalHandlerOptions.ALL
    rclpy.init(signal_handler_options=options)
    node = None
    try:
        # In the graph's namespace (/pbd, or /NAME/pbd: pbd --namespace), so a relative
        # name a command is given (pbd echo model) is the graph's.
        node = rclpy.create_node(f"_pbd_{purpose}_{os.getpid()}", namespace=graph.root(),
                                 start_parameter_services=False, enable_rosout=False)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        shutdown_context()


# ------------------------------------------------------------------------- services

#: How long a command waits by default for a service or an action server to be discovered
#: (``--wait``): a new process on a loaded 2-core machine took more than 5 s to discover a
#: just restarted node; ``pbd echo --wait`` has the same default.
DISCOVERY_WAIT = 10.0


def call_service(node, srv_type, name: str, request, *, wait: float = DISCOVERY_WAIT,
                 timeout: float = 10.0, hint: str = ""):
    """
    Call ``name`` and return the response; ServiceUnavailable says what went wrong.

    ``wait`` bounds the wait for the service to be discovered, ``timeout`` the wait for
    its response; ``hint`` is added to the "not available" message (which node serves it).
    """
    client = node.create_client(srv_type, name)
    try:
        if not client.wait_for_service(timeout_sec=wait):
            raise ServiceUnavailable(f"no {name} service within {wait} s"
                                     + (f" ({hint})" if hint else ""))
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        if not future.done():
            raise ServiceUnavailable(f"{name} gave no response within {timeout} s")
        return future.result()
    finally:
        node.destroy_client(client)


def add_wait_arguments(parser, wait: float = DISCOVERY_WAIT, timeout: float = 10.0) -> None:
    """Add the --wait/--timeout options of every command that calls a service."""
    parser.add_argument("--wait", type=float, default=wait, metavar="SECONDS",
                        help=f"how long to wait for the service to appear (default {wait:g})")
    parser.add_argument("--timeout", type=float, default=timeout, metavar="SECONDS",
                        help=f"how long to wait for the response (default {timeout:g})")


def call_once(prog: str, srv_type, name: str, request, args, hint: str = ""):
    """
    One call from a short-lived hidden node, for a ``pbd PROG`` command.

    Uses ``args.wait``/``args.timeout`` (see :func:`add_wait_arguments`). Returns the
    response, or None after printing ``pbd PROG: <why>`` to stderr when the service is
    missing or silent (commands then exit 2).
    """
    with cli_node(prog) as node:
        try:
            return call_service(node, srv_type, name, request, wait=args.wait,
                                timeout=args.timeout, hint=hint)
        except ServiceUnavailable as err:
            print(f"pbd {prog}: {err}", file=sys.stderr)
            return None


# ------------------------------------------------------------------------- actions

def run_action(node, action_type, name: str, goal, *, wait: float = DISCOVERY_WAIT,
               timeout: float = 600.0, feedback=None, hint: str = ""):
    """
    Send ``goal`` to the action ``name`` and spin until it ends: ``(status, result)``.

    ``feedback(msg)`` is called with each feedback message as it arrives. Ctrl-C (or
    ``timeout`` seconds without an end) cancels the goal, then waits for the server to
    end it, so the robot stops as the server's cancel promises. ServiceUnavailable when no
    server appears within ``wait`` seconds or the goal is not answered.
    """
    from ..action_client import ActionClient

    client = ActionClient(node, action_type, name)
    try:
        if not client.wait_for_server(timeout_sec=wait):
            raise ServiceUnavailable(f"no {name} action within {wait} s"
                                     + (f" ({hint})" if hint else ""))
        sent = client.send_goal_async(
            goal, feedback_callback=(lambda m: feedback(m.feedback)) if feedback else None)
        rclpy.spin_until_future_complete(node, sent, timeout_sec=wait)
        if not sent.done():
            raise ServiceUnavailable(f"{name} did not take the goal within {wait} s")
        handle = sent.result()
        if not handle.accepted:
            raise ServiceUnavailable(f"{name} rejected the goal")
        result = handle.get_result_async()
        try:
            rclpy.spin_until_future_complete(node, result, timeout_sec=timeout)
        except KeyboardInterrupt:
            pass
        if not result.done():
            print(f"stopping: canceling the goal of {name}", file=sys.stderr)
            handle.cancel_goal_async()
            rclpy.spin_until_future_complete(node, result, timeout_sec=timeout)
            if not result.done():
                raise ServiceUnavailable(f"{name} did not end the canceled goal")
        return result.result().status, result.result().result
    finally:
        client.destroy()


def cancel_all_goals(node, cancel_service: str, *, wait: float = DISCOVERY_WAIT,
                     timeout: float = 10.0, hint: str = ""):
    """
    Ask an action to cancel every goal it has; return the goals now canceling.

    ``cancel_service`` is the action's (see ``graph.Action.cancel_service``).

    The request names no goal (all-zero id and stamp), which ROS 2 defines as "every
    goal", so it stops a goal whoever sent it. An empty list: nothing was running.
    """
    from action_msgs.srv import CancelGoal

    answer = call_service(node, CancelGoal, cancel_service, CancelGoal.Request(),
                          wait=wait, timeout=timeout, hint=hint)
    return list(answer.goals_canceling)


# ------------------------------------------------------------------------- topics

def latest_message(prog: str, msg_type, topic: str, wait: float):
    """
    Return the newest sample of the latched ``topic`` within ``wait`` seconds, or None.

    The subscription is transient_local, so what the publisher keeps arrives at once;
    several queued samples may arrive together, and the last one is current.
    """
    received = []
    with cli_node(prog) as node:
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(msg_type, topic, received.append, qos)
        if not wait_until(node, lambda: received, wait):
            return None
        rclpy.spin_once(node, timeout_sec=0.0)
    return received[-1]


# ------------------------------------------------------------------------- discovery

def add_discovery_arguments(parser) -> None:
    """Add the --spin-time option of the commands that list the graph."""
    parser.add_argument(
        "--spin-time", type=float, default=DEFAULT_SPIN_TIME, metavar="SECONDS",
        help="listen for discovery at least this long (default "
             f"{DEFAULT_SPIN_TIME}: Fast DDS re-announces every 3 s), then until the graph "
             f"has been unchanged for {DEFAULT_QUIET} s (at most {4 * DEFAULT_QUIET} s more)")


def is_hidden(name: str) -> bool:
    """ROS hides names with a part starting with an underscore."""
    return any(part.startswith("_") for part in name.split("/") if part)


# ------------------------------------------------------------------------- launch files

def find_launch_file(package: str, file: str) -> Path:
    """
    Return the one file named ``file`` under the package's share folder.

    UsageError if none or several.
    """
    share = Path(find_package_share(package))
    direct = share / file
    if direct.is_file():
        return direct
    matches = sorted(p for p in share.rglob(Path(file).name) if p.is_file())
    if not matches:
        raise UsageError(f"no file {file!r} in package {package!r} (searched {share})")
    if len(matches) > 1:
        raise UsageError(f"several files named {file!r} in {package!r}: "
                         + ", ".join(str(m) for m in matches))
    return matches[0]
