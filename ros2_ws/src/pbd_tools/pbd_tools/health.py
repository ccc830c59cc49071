"""
A node's health, reported the standard way (``/diagnostics``) and on ``/pbd/status``.

Every node of the graph makes one :class:`Health` and reports through it what it
accepted or refused::

    self.health = Health(self)
    self.health.report(OK, demo_id, "demonstration 3: subset [...]")

Each report is logged (at the matching severity), published once on ``status``
(``pbd_msgs/NodeStatus``, latched: the graph's own tools and tests read it) and as a
``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``, the topic standard ROS tools
(``ros2 topic echo /diagnostics``, the diagnostic aggregator, rqt_robot_monitor) read.
The newest status is sent on ``/diagnostics`` again every ``period`` seconds, as
diagnostic_updater does, so a monitor that starts late sees every node at once, and a
node that stopped reporting shows as stale there. A node that has reported nothing yet
is OK, "running".

One ``DiagnosticStatus`` per node: ``name`` is the node's fully qualified name
(``/pbd/learner``, the same as ``NodeStatus.node``), ``hardware_id`` what the node runs
on (the host, or what it simulates), ``level`` and ``message`` those of the report, and
``values`` the id the report is about (``subject``: a demonstration, question,
execution ...) and how many reports the node has made.

Levels: OK for what was done; WARN for a refusal (bad or untimely input: the node is
fine and changed nothing) and for a passing condition; ERROR only for a failure of the
node itself (a saved state it could not restore, an execution that failed). A WARN is
an event, not a state, so it clears: on ``/diagnostics`` it is shown until the next
report or for ``clear_after`` seconds (default 5), after which the node shows OK again
with the message "running; last warning: ..." (diagnostic_updater style: the status
says how the node is now, and a monitor that polls every few seconds still sees the
warning). ``status`` keeps the report itself (latched): it is the record of what was
refused. An ERROR stays until the next report.

Every text is bounded here, whatever the caller quotes: the subject is cut to
``SUBJECT_CHARS``, the message by :func:`pbd_tools.bounded.cut` (``REPORT_CHARS``), so
no report of any node carries a megabyte input back.
"""
from __future__ import annotations

import socket
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

from pbd_msgs.msg import NodeStatus

from . import graph
from .bounded import cut
from .qos import profile
from .session_folders import foreign_session, request_refusal

OK, WARN, ERROR = NodeStatus.OK, NodeStatus.WARN, NodeStatus.ERROR
#: A report's subject is cut to this many characters: it names what the report is about
#: (an id), and a malformed request's id can be megabytes long.
SUBJECT_CHARS = 80
# NodeStatus and DiagnosticStatus use the same numbers for the same levels.
assert (OK, WARN, ERROR) == tuple(ord(level) for level in (
    DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR))


class Health:
    """The health of ``node``: its newest report, on ``/diagnostics`` and ``status``."""

    def __init__(self, node, hardware_id: str = "", period: float = 1.0,
                 clear_after: float = 5.0):
        """
        Create both publishers and the timer; publish "running" (OK) at once.

        ``hardware_id`` defaults to the host name (the nodes are software on this machine);
        a WARN is shown on ``/diagnostics`` for ``clear_after`` seconds at most.
        """
        self.node = node
        self.hardware_id = hardware_id or socket.gethostname()
        self.status_pub = node.create_publisher(NodeStatus, graph.STATUS.name,
                                                profile(graph.STATUS))
        self.diagnostics_pub = node.create_publisher(DiagnosticArray, graph.DIAGNOSTICS.name,
                                                     profile(graph.DIAGNOSTICS))
        self._lock = threading.Lock()
        self._newest = (OK, "", "running")
        self._since = time.monotonic()
        self.clear_after = clear_after
        self._reports = 0
        self.timer = node.create_timer(period, self.publish_diagnostics)
        self.publish_diagnostics()

    def report(self, level: int, subject: str, message: str) -> None:
        """Log ``message`` and publish it as the node's status, about ``subject`` (both cut)."""
        subject, message = subject[:SUBJECT_CHARS], cut(message)
        log = self.node.get_logger()
        # One call site per severity: rclpy refuses a call site whose severity changes.
        if level == ERROR:
            log.error(message)
        elif level == WARN:
            log.warning(message)
        else:
            log.info(message)
        with self._lock:
            self._newest = (level, subject, message)
            self._since = time.monotonic()
            self._reports += 1
        self.status_pub.publish(NodeStatus(
            header=self._header(), node=self.node.get_fully_qualified_name(), level=level,
            subject=subject, message=message))
        self.publish_diagnostics()

    def diagnostic_status(self) -> DiagnosticStatus:
        """Return the node's newest status as a ``DiagnosticStatus`` (a WARN clears)."""
        with self._lock:
            (level, subject, message), reports = self._newest, self._reports
            if level == WARN and time.monotonic() - self._since > self.clear_after:
                level, message = OK, f"running; last warning: {message}"
        return DiagnosticStatus(
            level=bytes([level]), name=self.node.get_fully_qualified_name(), message=message,
            hardware_id=self.hardware_id,
            values=[KeyValue(key="subject", value=subject),
                    KeyValue(key="reports", value=str(reports))])

    def publish_diagnostics(self) -> None:
        """Publish the newest status on ``/diagnostics`` (the timer calls this too)."""
        self.diagnostics_pub.publish(DiagnosticArray(header=self._header(),
                                                     status=[self.diagnostic_status()]))

    def _header(self) -> Header:
        return Header(stamp=self.node.get_clock().now().to_msg())


def refused_foreign(health: Health, own: str, named: str, what: str) -> bool:
    """Report (WARN) and return True when ``what``, naming session ``named``, is not ``own``'s."""
    return _warned(health, what, foreign_session(own, named, what)) is not None


def refused_request(health: Health, own: str, request, what: str) -> str | None:
    """
    Report (WARN) and return why ``request`` of another session is refused; None: take it.

    Every server of the graph (the world's, the observer's, the executor's, the learner's
    services and actions) checks a request or goal with this first: its ``session_id``
    against the server's own session ``own``
    (:func:`pbd_tools.session_folders.request_refusal`), before anything of the server's
    state is read or changed. The server answers a refused one not accepted (success and
    busy false) with the returned reason as its message; ``what`` names the request
    ("reset_scene request") in the reason and as the report's subject.
    """
    return _warned(health, what, request_refusal(own, request.session_id, what))


def _warned(health: Health, what: str, why: str | None) -> str | None:
    """Report ``why`` (WARN, which clears) about ``what`` when there is one; return it."""
    if why:
        health.report(WARN, what, why)
    return why
