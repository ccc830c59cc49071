"""
The instructor's verdicts on the robot's executions: taken once each, checked first.

:func:`judge` takes a :class:`~pbd_sim.execution_record.Verdict` for an execution of an
:class:`~pbd_sim.execution_record.ExecutionRecord` and answers with a :class:`Judged`:

* a verdict for an execution that has none is accepted and kept (saved);
* the same verdict again (a retry after a lost answer, the instructor's restart, the
  executor hearing its own verdict back on ``judgments``) is accepted ("already judged
  ...: same verdict") and changes nothing;
* it is refused, and nothing changes, for an id the record does not keep (unknown, or
  older than the newest ``executions_kept``), an execution interrupted by a restart of
  the executor, a verdict that contradicts the one taken, and bad corrections.

A wrong verdict may carry *corrections*, where misplaced blocks belong: each names a
block and a place of that execution's scene other than the robot's choice (a block
once). They become a partial demonstration (:func:`pbd_sim.matching_task.correction_record`,
id :func:`~pbd_sim.matching_task.correction_id`): the right place a positive instance, the
robot's a negative, which the learner learns from. Corrections with a correct verdict
contradict it and are refused, and the verdict with them.

A refusal names the execution id cut to :data:`ID_CHARS` characters: the id comes from
outside and may be of any length.
"""
from __future__ import annotations

from dataclasses import dataclass

from pbd_learner.wording import count, known

from .execution_record import ExecutionRecord, Verdict
from .matching_task import correction_id, correction_record

ID_CHARS = 100   # of an execution id shown in a refusal


@dataclass(frozen=True)
class Judged:
    """The answer to a verdict: accepted or not, why, and what to publish."""

    accepted: bool
    message: str
    verdict: Verdict | None = None     # a verdict newly taken (None: nothing changed)
    correction: dict | None = None     # its corrections as a demonstration record

    @property
    def changed(self) -> bool:
        return self.verdict is not None


def judge(record: ExecutionRecord, verdict: Verdict) -> Judged:
    """Take ``verdict`` for its execution in ``record``, or say why not (module docstring)."""
    execution_id = verdict.execution_id
    with record.lock:
        execution = record.executions.get(execution_id)
        taken = execution.verdict if execution is not None else None
        if taken is not None and taken.repeats(verdict):
            return Judged(True, f"execution {execution_id} was already judged "
                                f"{_word(taken.correct)}: same verdict, nothing changed")
        correction, refusal = None, _refusal(record, verdict)
        if not refusal and verdict.corrections:
            try:
                correction = correction_record(
                    execution.scene, {b: (q, execution.robot.get(b))
                                      for b, q in verdict.corrections},
                    correction_id(execution_id))
            except ValueError as err:
                refusal = f"correction refused: {err} (execution {execution_id})"
        if refusal:
            return Judged(False, refusal)
        record.record_verdict(verdict)
    return Judged(True, f"execution {execution_id} judged {_word(verdict.correct)}"
                  + (f"; {count(len(verdict.corrections), 'correction')} sent as "
                     f"{correction['demonstration_id']}" if correction else ""),
                  verdict, correction)


def _refusal(record: ExecutionRecord, verdict: Verdict) -> str:
    """Why ``verdict`` is refused before its corrections are checked ("": it is not)."""
    execution = record.executions.get(verdict.execution_id)
    if execution is None:
        shown = verdict.execution_id[:ID_CHARS]
        return (f"unknown execution id {shown!r}"
                f"{'...' if len(verdict.execution_id) > ID_CHARS else ''} (known: "
                f"{known(record.executions)}; the executor takes verdicts for its "
                f"{record.executions_kept} newest executions)")
    if execution.interrupted:
        return (f"execution {verdict.execution_id} was interrupted by a restart of the "
                f"executor and cannot be judged (model {execution.revision} is executed "
                f"again under a new id)")
    if execution.verdict is not None:
        return (f"execution {verdict.execution_id} was already judged "
                f"{_word(execution.verdict.correct)} (a different verdict is refused)")
    if not verdict.corrections:
        return ""
    if verdict.correct:
        return "corrections come with a wrong verdict (the robot was right, you said)"
    blocks = [b for b, _ in verdict.corrections]
    if len(set(blocks)) != len(blocks):
        return f"a block is corrected twice: {known(blocks)}"
    if execution.scene is None:
        return (f"execution {verdict.execution_id} has no scene kept: its corrections "
                f"cannot be checked")
    return ""


def _word(correct: bool) -> str:
    return "correct" if correct else "wrong"
