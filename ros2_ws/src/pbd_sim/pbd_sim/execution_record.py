"""
What the executor keeps of its executions, in memory and as its session's ``executor.json``.

:class:`ReceivedModels` keeps the newest ``models_kept`` model revisions received, in
memory only, for goals to name (an older one is refused: "no model with revision 3 ...
(the executor keeps the 32 newest)"). An :class:`ExecutionRecord` holds the models
executed (each by its :func:`model_key`), the executions with their scene, the robot's
placements and their verdict, the one running, the count that numbers execution ids,
and the last report. Every change is handed at once, as the whole document, to the
``save`` callable it was made with (the executor node writes it to ``executor.json``; a
test keeps it), so a process killed at any moment leaves the state of its last change.

Restarts. :meth:`ExecutionRecord.restore` takes up the document a process before saved.
Its models are not executed again; an execution that was running when it was killed is
*interrupted*: it never had a report, it can never be judged (:mod:`pbd_sim.judging`),
and its model is executed again under a new id. The new process numbers its executions
on from the old count, under its own token (``exec-<token>-<n>``), so no id repeats.

Bounds. The newest ``executions_kept`` executions and the keys of the newest
``models_kept`` models are kept, in memory and in the document alike: a verdict names a
recent execution, and a model republished by a restarted learner is its newest. A
document of a larger bound is cut to these on restore.

The document (``executor.json``)::

    {"count": 3, "running": {"execution_id": "exec-k3x9f2-3", "revision": 5} or null,
     "finished": [model keys, oldest first],
     "executions": {execution id: {"revision": 4, "scene": Scene.to_dict(),
                                   "robot": {block: place or null}, "verdict": ... or null}
                    or {"revision": 2, "interrupted": true}, oldest first},
     "last_report": the last ExecutionReport as message data, or null}

A verdict is kept as its ``pbd_msgs/Judgment`` message's fields (:meth:`Verdict.to_data`).
This module knows no ROS: the node converts messages to and from these plain values.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import hashlib
import json
import threading
from typing import Any, Callable, Iterable, Mapping

from pbd_learner.wording import known

from .matching_task import Scene


class ReceivedModels:
    """
    The newest ``kept`` task models by revision, and the newest received, for goals to name.

    A model is anything with ``revision``, ``tree`` (empty: none yet) and
    ``open_question_id`` ("" when none is open): the node keeps TaskModel messages.
    """

    def __init__(self, kept: int = 32):
        self.kept = kept
        self.models: dict[int, Any] = {}   # revision -> the newest model with it
        self.newest = None
        self._lock = threading.Lock()

    def add(self, model) -> None:
        with self._lock:
            self.models.pop(model.revision, None)   # a revision received again is the newest
            self.models[model.revision] = self.newest = model
            _keep_newest(self.models, self.kept)

    def to_execute(self, revision: int) -> tuple[Any, str]:
        """Find the model a goal names (0: the newest): (model, "") or (None, why not)."""
        with self._lock:
            model = self.newest if revision == 0 else self.models.get(revision)
            kept = sorted(self.models)
        if model is None:
            return None, (f"no model with revision {revision} (known: {known(kept)}; the "
                          f"executor keeps the {self.kept} newest)" if revision
                          else "no model yet: demonstrate the task first")
        if not model.tree:
            return None, f"model {model.revision} has no decision tree yet"
        if model.open_question_id:
            return None, (f"model {model.revision} waits for the answer to "
                          f"{model.open_question_id}")
        return model, ""


def model_key(strategy: str, last_demonstration_id: str, subset: Iterable[str],
              alternatives: Iterable[Iterable[str]]) -> str:
    """
    Return what tells two models apart for execution, as a digest (kept in executor.json).

    The strategy, last demonstration, subset and alternatives (each a feature list): a
    restarted learner republishing a model it published before gives the same key, and
    it is not executed again. A SHA-256 digest of them, not the text: ``exact``'s
    alternatives run to kilobytes a model, and executor.json is written on every change.
    """
    return hashlib.sha256(json.dumps(
        [strategy, last_demonstration_id, [str(f) for f in subset],
         [[str(f) for f in a] for a in alternatives]]).encode()).hexdigest()


@dataclass(frozen=True)
class Verdict:
    """The instructor's verdict on one execution, as a ``pbd_msgs/Judgment`` says it."""

    execution_id: str
    correct: bool
    comment: str = ""
    corrections: tuple[tuple[str, str], ...] = ()   # (block id, the place it belongs on)
    stamp: tuple[int, int] = (0, 0)                 # (sec, nanosec) when it was taken

    def repeats(self, other: "Verdict") -> bool:
        """Tell whether ``other`` says the same (correct or not, the same corrections)."""
        return self.correct == other.correct and self.corrections == other.corrections

    def to_data(self) -> dict:
        """Return the verdict as the Judgment message's fields (executor.json's form)."""
        return {"header": {"stamp": {"sec": self.stamp[0], "nanosec": self.stamp[1]},
                           "frame_id": ""},
                "execution_id": self.execution_id, "correct": self.correct,
                "comment": self.comment,
                "corrections": [{"block_id": b, "place_id": q} for b, q in self.corrections]}

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> "Verdict":
        """Return the verdict :meth:`to_data` gave (missing fields at their defaults)."""
        stamp = data.get("header", {}).get("stamp", {})
        return cls(str(data.get("execution_id", "")), bool(data.get("correct", False)),
                   str(data.get("comment", "")),
                   tuple((str(c.get("block_id", "")), str(c.get("place_id", "")))
                         for c in data.get("corrections", [])),
                   (int(stamp.get("sec", 0)), int(stamp.get("nanosec", 0))))


@dataclass
class Execution:
    """
    One execution the executor keeps: finished (it had a report) or interrupted.

    ``robot`` maps every block of the plan to the place the robot put it on (None: it
    stayed). An interrupted execution has no scene, no placements and never a verdict.
    """

    revision: int
    scene: Scene | None = None
    robot: dict[str, str | None] = field(default_factory=dict)
    verdict: Verdict | None = None
    interrupted: bool = False
    # the scene as data, made once: the document is made on every change, and the scenes
    # of 64 executions are most of it (a third of a save's time, made every time)
    _scene_data: dict | None = field(default=None, init=False, repr=False, compare=False)

    def to_data(self) -> dict:
        if self.interrupted:
            return {"revision": self.revision, "interrupted": True}
        if self._scene_data is None and self.scene is not None:
            self._scene_data = self.scene.to_dict()
        return {"revision": self.revision, "scene": self._scene_data,
                "robot": dict(self.robot),
                "verdict": self.verdict.to_data() if self.verdict is not None else None}

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> "Execution":
        if data.get("interrupted"):
            return cls(int(data["revision"]), interrupted=True)
        verdict = data.get("verdict")
        return cls(int(data["revision"]),
                   Scene.from_dict(data["scene"]) if data.get("scene") else None,
                   dict(data.get("robot") or {}),
                   Verdict.from_data(verdict) if verdict is not None else None)


class ExecutionRecord:
    """
    The executor's executions and executed models, bounded, saved on every change.

    ``token`` is this process's (ids ``exec-<token>-<n>``); ``save(document)`` gets the
    whole document after every change. Safe to call from several threads: each method
    holds :attr:`lock` (reentrant, for :mod:`pbd_sim.judging`, which checks and records a
    verdict under it).
    """

    def __init__(self, token: str, executions_kept: int = 64, models_kept: int = 32,
                 save: Callable[[dict], None] | None = None):
        if executions_kept < 1 or models_kept < 1:
            raise ValueError(f"an execution record keeps at least one execution and one "
                             f"model, not {executions_kept} and {models_kept}")
        self.token = token
        self.executions_kept = executions_kept
        self.models_kept = models_kept
        self.lock = threading.RLock()
        self._save = save or (lambda document: None)
        self.executions: dict[str, Execution] = {}   # oldest first
        self.finished: list[str] = []                # keys of the models executed, oldest first
        self.taken: dict[str, None] = {}             # keys of the models queued or executed
        self.running: dict | None = None             # {"execution_id", "revision"}
        self.count = 0
        self.last_report: dict | None = None

    # ---------------------------------------------------------------- restart
    def restore(self, document: Mapping[str, Any] | None, source: str = "the document"
                ) -> tuple[str, int] | None:
        """
        Take up the ``document`` a process before saved (None: there was none).

        Returns (execution id, model revision) of the execution it was running, now
        interrupted, or None. The document is saved again, cut to the bounds. A document
        that is not one raises ValueError, naming ``source``, and changes nothing.
        """
        if not document:
            return None
        with self.lock:
            try:
                count = int(document.get("count", 0))
                finished = [str(k) for k in document.get("finished", [])]
                executions = {str(i): Execution.from_data(e)
                              for i, e in document.get("executions", {}).items()}
                running, interrupted = document.get("running"), None
                if running:
                    interrupted = (str(running["execution_id"]), int(running["revision"]))
            except (AttributeError, KeyError, TypeError, ValueError) as err:
                raise ValueError(f"{source} is not an executor state ({type(err).__name__}: "
                                 f"{str(err)[:200]})") from None
            self.count, self.finished, self.executions = count, finished, executions
            self.taken = dict.fromkeys(finished)
            self.last_report = document.get("last_report")
            if interrupted:
                self.executions.pop(interrupted[0], None)
                self.executions[interrupted[0]] = Execution(interrupted[1], interrupted=True)
            self._forget()
            self._changed()
        return interrupted

    # ------------------------------------------------------------- executions
    def take_model(self, key: str) -> bool:
        """Note a model to execute: False when it was queued or executed before."""
        with self.lock:
            if key in self.taken:
                return False
            self.taken[key] = None
            self._forget()
            return True

    def begin(self, revision: int) -> tuple[str, int]:
        """Start the next execution (saved as running): (its id, its number)."""
        with self.lock:
            self.count += 1
            execution_id = f"exec-{self.token}-{self.count}"
            self.running = {"execution_id": execution_id, "revision": int(revision)}
            self._changed()
            return execution_id, self.count

    def abandon(self) -> None:
        """Drop the running execution: it failed, and was reported so (no interruption)."""
        with self.lock:
            self.running = None
            self._changed()

    def finish(self, execution_id: str, revision: int, key: str, scene: Scene,
               robot: Mapping[str, str | None], report: dict) -> None:
        """
        Record a finished execution, to be judged (saved before its report is published).

        ``key`` is its model's :func:`model_key`; ``report`` the report as message data,
        republished by a restarted executor.
        """
        with self.lock:
            self.executions.pop(execution_id, None)
            self.executions[execution_id] = Execution(int(revision), scene, dict(robot))
            self.finished = [k for k in self.finished if k != key] + [key]
            self.running = None
            self.last_report = report
            self._forget()
            self._changed()

    def record_verdict(self, verdict: Verdict) -> None:
        """Keep the verdict of an execution that is kept (:mod:`pbd_sim.judging` checks it)."""
        with self.lock:
            self.executions[verdict.execution_id].verdict = verdict
            self._changed()

    # ------------------------------------------------------------------- state
    def document(self) -> dict:
        """Return what is kept, as executor.json holds it (module docstring)."""
        with self.lock:
            return {"count": self.count, "running": self.running,
                    "finished": list(self.finished),
                    "executions": {i: e.to_data() for i, e in self.executions.items()},
                    "last_report": self.last_report}

    def _forget(self) -> None:
        """Keep the newest ``*_kept`` executions and models only (with the lock)."""
        _keep_newest(self.executions, self.executions_kept)
        _keep_newest(self.taken, self.models_kept)
        del self.finished[:-self.models_kept]

    def _changed(self) -> None:
        self._save(self.document())


def _keep_newest(mapping: dict, limit: int) -> None:
    """Drop the oldest (first inserted) keys of ``mapping`` beyond ``limit``."""
    for old in list(mapping)[:max(len(mapping) - limit, 0)]:
        del mapping[old]
