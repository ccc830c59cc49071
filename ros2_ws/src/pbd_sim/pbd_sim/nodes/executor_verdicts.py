"""
The executor's verdicts: a ``Judge`` call or a ``Judgment`` taken by :mod:`pbd_sim.judging`.

A mixin of :class:`pbd_sim.nodes.executor_node.ExecutorNode` (its ROS plumbing for
verdicts, apart so that the node's module stays short): one taken is republished on
``judgments``, its corrections on ``demonstrations``; a message or a ``judge`` call of
another teaching session is refused with a WARN.
"""
from __future__ import annotations

from pbd_msgs.msg import Judgment
from pbd_msgs.srv import Judge
from pbd_tools.health import OK, refused_foreign, refused_request, WARN

from .execution_msgs import correction_msg, judgment_msg, verdict_from_msg
from ..judging import judge


class Verdicts:
    """``_judge``, ``_on_judgment``, ``_take_verdict`` and ``_foreign`` of the executor node."""

    def _foreign(self, named: str, what: str) -> bool:
        """Report (WARN) and return True when a message names another teaching session."""
        return refused_foreign(self.health, self.p["session"], named, what)

    def _on_judgment(self, msg: Judgment) -> None:
        if not self._foreign(msg.session_id, f"judgment of {msg.execution_id[:40]}"):
            self._take_verdict(msg, Judge.Response())

    def _judge(self, request, response):
        """Serve a ``judge`` call: refused when it names another session, else taken."""
        if why := refused_request(self.health, self.p["session"], request, "judge request"):
            response.accepted, response.message = False, why   # no verdict stored
            return response
        return self._take_verdict(request, response)

    def _take_verdict(self, request, response):
        """Take the verdict of ``request`` (a Judge request or a Judgment) by the rules."""
        stamp = self.get_clock().now().to_msg()
        judged = judge(self.record, verdict_from_msg(request, stamp))
        response.accepted, response.message = judged.accepted, judged.message
        if not judged.accepted:
            self.health.report(WARN, request.execution_id or "judge",
                               f"judgment refused: {judged.message}")
            return response
        if not judged.changed:
            return response   # a retry, or our own verdict heard back: nothing changed
        self.judgment_pub.publish(judgment_msg(judged.verdict, self.p["session"]))
        if judged.correction is not None:
            self.correction_pub.publish(correction_msg(judged.correction, stamp,
                                                       self.p["session"]))
        self.health.report(OK, request.execution_id,
                           judged.message + (f": {request.comment}" if request.comment else ""))
        return response
