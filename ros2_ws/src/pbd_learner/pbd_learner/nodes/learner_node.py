"""
The learner node: incremental feature set refinement on every demonstration.

A thin adapter over :class:`pbd_learner.learning_session.LearningSession`. Subscribes
``demonstrations`` (latched history, so a restarted learner is re-sent what it missed;
and volatile too, so a default-QoS publisher such as ``ros2 topic pub`` is heard),
stores each accepted demonstration in SQLite before publishing, and publishes the
promising subset, its decision tree and the suspected placements on ``model``
(latched: the newest) and ``model_history`` (latched deep: every revision, for a reader
that joins late), the open question on ``question``, and the stored demonstrations on
``history`` (each of these names the learner's session, ``session_id``). Serves
``answer_question`` and ``retract_demonstration`` (take a demonstration, or one
placement, back; or restore it: a stored record, the model is relearnt). On start it
replays the store and republishes the same model, under the same revision: revisions
are counted in the store and never repeat across restarts (a model that differs from
the last one published gets the next). Rejected input
(a malformed demonstration, an answer to a question that is not open, a retraction of
something unknown, an answer or a retraction that names another teaching session:
:func:`pbd_tools.health.refused_request`) is refused with the reason, logged, reported on
``status`` and changes nothing.

It trusts no demonstration: each one (the observer's, and the executor's corrections) is
checked against the schema the observer declares on ``schema`` (latched; checks in
:mod:`pbd_learner.schema`), never against the first demonstration seen. Until a schema
is declared, demonstrations are held in memory (at most 200, each within
``max_instances``; reported WARN) and learnt from once it is. A refused demonstration
(another feature list, a value outside its domain or not finite, labels all 0, a block
with no or two positives, a (block, place) pair twice, more than ``max_instances``
instances, an id or name over 128 characters, a second demonstration of a scene, one
that names another teaching session) is reported WARN (a refusal: it clears,
:mod:`pbd_tools.health`) with the reason and
nothing is stored. A known id with the
same content is a quiet re-delivery; with different content it is refused loudly,
naming both. A schema that contradicts the stored demonstrations is refused too.
Demonstrations are taken in a callback group of their own (on a multi-threaded
executor), so a huge one never holds up the services, and as serialized bytes: the
instance count is read from them (:func:`schema_msgs.peek_demonstration`) before the
message is built, so a huge one is refused without turning it into Python objects.

Parameters
----------
strategy : str, default "paper"
    The refinement strategy (``pbd learn --help`` lists them); changing it at run time
    relearns from every stored demonstration.
session : str, default ""
    The teaching session (:mod:`pbd_tools.session_folders`): with ``database`` "", the store is
    ``learner.sqlite3`` in ``~/.ros/pbd/sessions/<session>/``, and ``session.json`` there
    records when it was created and last used, its task and strategy (``pbd sessions``).
    "" with ``database`` "": a fresh session of its own (its id is logged). The launch
    files pass one fresh id per launch, or the one named to resume.
task : str, default ""
    The task being taught, recorded in ``session.json`` only (the learner never uses the
    hidden rule); resuming a session with another task is reported as a WARN.
database : str, default ""
    Where accepted demonstrations are kept, instead of the session's store (an explicit
    file wins over ``session``); ":memory:" keeps nothing across restarts.
fresh_start : bool, default False
    Forget the stored demonstrations when the node starts. A fresh session has none, so
    it is for an explicit ``database`` (or to restart a named session from nothing);
    resuming a session keeps its demonstrations, which is why the default is False.
ask_suspects : bool, default True
    Ask about the most confident suspected placement ("you put b0 on p2; everything
    else says p1. Was that a mistake?"; strategies that suspect placements: ``robust``).
ask_features : bool, default False
    While several subsets fit every demonstration (``exact``, ``robust``), ask whether the
    feature that splits them most evenly matters.
max_questions : int, default 2
    At most this many questions after each demonstration (0 asks none).
deadline_ms : int, default 0
    Longest search of one update (``robust``; milliseconds; 0: none, every update exact).
    At the deadline the model is the best explanation found, published with ``certain``
    false and a proven lower bound on the least cost (``cost_lower_bound``); the next
    update carries on from there. Off by default: a wall-clock deadline makes what is
    learned depend on the machine's load, so runs would no longer repeat, and the search
    overshoots it (up to 3.8 s with 200 ms on the hardest run measured:
    results/speed/explanations-hard.md).
max_instances : int, default 2000
    A demonstration of more instances is refused (counted before anything else is done
    with it).

The questions (:mod:`pbd_learner.questions`) are answered through ``answer_question``
(``pbd answer``, the console's buttons, or the scripted instructor with
``answer_questions:=true``); the answer is used at once and stored with the
demonstrations. An empty question means none is open; turning asking off withdraws an
open question (the model is republished with none open, so the executor acts).

The robot asks before it acts
-----------------------------
The question is decided *before* the model is published, and the model carries its id
(``TaskModel.open_question_id``; empty: none open), so a reader of ``model`` alone knows
whether the learner still waits for an answer: the executor executes only a model with no
open question. An accepted answer publishes a new model revision for the same
demonstration (same ``last_demonstration_id``) that carries the next question or none.
The question is published on ``question`` before the model that names it.

"""
from __future__ import annotations

import hashlib
import json
import sys
import threading

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Header

from pbd_msgs.msg import (Demonstration, DemonstrationHistory, FeatureSchema as FeatureSchemaMsg,
                          Question as QuestionMsg, TaskModel)
from pbd_msgs.srv import AnswerQuestion, RetractDemonstration
from pbd_tools import graph, session_folders
from pbd_tools.health import Health, OK, refused_request, WARN
from pbd_tools.message_data import message_to_ordereddict
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile, subscribe_latched
from pbd_tools.spin import spin_node

from .conversions import history_to_msg, question_to_msg, update_to_msg
from .schema_msgs import read_demonstration, schema_from_msg
from ..dataset import DatasetError
from ..demonstration_store import DemonstrationStore
from ..learning_session import LearningSession, QuestionError, RetractionError
from ..questions import QuestionPolicy
from ..schema import (content_difference, content_key, DemonstrationInput, Intake,
                      MAX_INSTANCES, SchemaError)
from ..strategies import available_strategies

PARAMETERS = (
    Param("strategy", "paper", "refinement strategy", choices=available_strategies),
    Param("session", "", "teaching session whose folder holds the store ('': a fresh one)",
          read_only=True, check=session_folders.session_id_refusal),
    Param("task", "", "the task taught, recorded in the session's session.json",
          read_only=True),
    Param("database", "",
          "SQLite file of accepted demonstrations ('': the session's; ':memory:' for none)",
          read_only=True),
    Param("fresh_start", False, "forget the stored demonstrations on start", read_only=True),
    Param("ask_suspects", True, "ask whether a suspected placement was a mistake"),
    Param("ask_features", False, "ask whether a feature matters while several subsets fit"),
    Param("max_questions", 2, "at most this many questions after each demonstration",
          minimum=0, maximum=1000),
    Param("deadline_ms", 0, "robust: longest search per update (ms; 0: none)", minimum=0,
          maximum=3_600_000),
    Param("max_instances", MAX_INSTANCES, "a demonstration of more instances is refused",
          read_only=True, minimum=1),
)


def _seconds(deadline_ms: int) -> float | None:
    """Return the strategy's deadline for the ``deadline_ms`` parameter (0: none)."""
    return deadline_ms / 1000.0 if deadline_ms > 0 else None


class LearnerNode(Node):

    def __init__(self, **kwargs):
        super().__init__("learner", **kwargs)
        self.model_pub = self.create_publisher(TaskModel, graph.MODEL.name, profile(graph.MODEL))
        self.models_pub = self.create_publisher(TaskModel, graph.MODELS.name,
                                                profile(graph.MODELS))
        self.question_pub = self.create_publisher(QuestionMsg, graph.QUESTION.name,
                                                  profile(graph.QUESTION))
        self.history_pub = self.create_publisher(DemonstrationHistory, graph.HISTORY.name,
                                                 profile(graph.HISTORY))
        self.health = Health(self)
        p = declare_parameters(self, PARAMETERS, on_change=self._on_parameters,
                               report=lambda text: self.health.report(WARN, "", text))
        self.published_question: QuestionMsg | None = None
        # The session is shared by the demonstration group's thread and the services'.
        self.lock = threading.RLock()
        self.intake = Intake(max_instances=p["max_instances"],
                             hold_limit=graph.DEMONSTRATION_HISTORY)
        self.contents: dict[str, int] | None = None   # stored id -> content hash (lazily)

        self.session_id, database = self._store_location(p)
        self.store = DemonstrationStore(database)
        if p["fresh_start"]:
            self.store.clear()
        self.session = LearningSession(self.store, p["strategy"], self._policy(),
                                       deadline=_seconds(p["deadline_ms"]))
        self._publish()     # the restored model (if any), its question (or none), the history
        if self.session.update is not None:
            self.health.report(OK, self.session.last_demonstration_id,
                               f"restored {len(self.store)} demonstrations: subset "
                               f"{list(self.session.update.subset)}")

        # Its own group: checking a big demonstration never delays an answer or a retraction.
        intake = MutuallyExclusiveCallbackGroup()
        subscribe_latched(self, FeatureSchemaMsg, graph.SCHEMA, self._on_schema,
                          callback_group=intake)
        # Raw: the size is read from the bytes before a huge message is built.
        subscribe_latched(self, Demonstration, graph.DEMONSTRATIONS, self._on_demonstration,
                          callback_group=intake, raw=True)
        self.create_service(AnswerQuestion, graph.ANSWER_QUESTION.name, self._on_answer)
        self.create_service(RetractDemonstration, graph.RETRACT_DEMONSTRATION.name,
                            self._on_retract)
        self.get_logger().info(
            f"session '{self.session_id}', strategy '{p['strategy']}', "
            f"{len(self.store)} stored demonstrations ({self.store.path})")

    def _store_location(self, p: dict) -> tuple[str, str]:
        """
        Return the session id ("" for none) and the store file the parameters ``p`` choose.

        An explicit ``database`` wins; otherwise the session's ``learner.sqlite3``, in a
        fresh session when none is named. A session's start is recorded in its
        ``session.json``.
        """
        session_id = p["session"] or ("" if p["database"] else session_folders.new_session_id())
        if session_id:
            before = session_folders.record_start(session_id, task=p["task"],
                                                  strategy=p["strategy"])
            if before.get("task") and p["task"] and before["task"] != p["task"]:
                self.health.report(WARN, session_id,
                                   f"session {session_id} was teaching {before['task']}, "
                                   f"now {p['task']}: its stored demonstrations are of "
                                   f"{before['task']}")
        if p["database"]:
            return session_id, p["database"]
        store = session_folders.session_dir(session_id) / session_folders.LEARNER_STORE
        return session_id, str(store)

    def _policy(self) -> QuestionPolicy:
        return QuestionPolicy(ask_features=self.get_parameter("ask_features").value,
                              ask_suspects=self.get_parameter("ask_suspects").value,
                              max_questions=self.get_parameter("max_questions").value)

    # ----------------------------------------------------------------- learning
    def _on_schema(self, msg: FeatureSchemaMsg) -> None:
        try:
            schema = schema_from_msg(msg)
            if schema == self.intake.schema:
                return      # the same declaration again (a restarted observer)
            with self.lock:
                stored = self.store.first()
                due = self.intake.set_schema(
                    schema, None if stored is None else stored.feature_names)
        except SchemaError as err:
            self.health.report(WARN, msg.schema_id, f"schema refused: {err}")
            return
        self.health.report(OK, schema.schema_id,
                           f"schema {schema.schema_id}: {len(schema.feature_names)} features"
                           + (", one positive per block" if schema.one_positive_per_block
                              else "") + (f"; {len(due)} held demonstrations due" if due
                                          else ""))
        for demo, refusal in due:
            self._take(demo, refusal)

    def _on_demonstration(self, raw: bytes) -> None:
        try:
            # Counted before anything is built from it: a huge message is refused at once.
            demo, refusal = read_demonstration(raw, self.intake.max_instances)
        except ValueError as err:    # not from a Demonstration publisher: DDS checks types
            self.health.report(WARN, "", f"unreadable demonstration: {err}")
            return
        if refusal:
            self._take(demo, refusal)
            return
        foreign = session_folders.foreign_session(self.session_id, demo.session_id, demo.name)
        if foreign:     # another graph's, in this namespace: never stored
            self.health.report(WARN, demo.demonstration_id, foreign)
            return
        with self.lock:
            due = self.intake.offer(demo)
        if not due:
            self.health.report(WARN, demo.demonstration_id,
                               f"held {demo.name}: no schema declared yet "
                               f"({len(self.intake.held)} waiting)")
        for demo, refusal in due:
            self._take(demo, refusal)

    def _take(self, demo: DemonstrationInput, refusal: str) -> None:
        """Learn from and store ``demo``, or report why not (``refusal``, or a conflict)."""
        demo_id = demo.demonstration_id
        if refusal:
            self.health.report(WARN, demo_id, f"{demo.name} rejected: {refusal}")
            return
        with self.lock:
            conflict = self._conflict(demo)
            if conflict:
                self.health.report(WARN, demo_id, conflict)
                return
            try:
                update = self.session.add_demonstration(
                    demo_id, demo.feature_names, demo.rows, demo.labels, blocks=demo.blocks,
                    places=demo.places, instructor=demo.instructor, scene_id=demo.scene_id)
            except DatasetError as err:
                self.health.report(WARN, demo_id, f"{demo.name} rejected: {err}")
                return
            if update is None:
                self.get_logger().debug(f"demonstration {demo_id} already learnt")
                return
            if self.contents is not None:
                self.contents[demo_id] = hash(content_key(demo))
            self._publish()
        test = "-" if update.test_accuracy is None else f"{update.test_accuracy:.2f}"
        self.health.report(OK, demo_id,
                           f"demonstration {update.demonstration}: subset "
                           f"{list(update.subset)}, train {update.train_accuracy:.2f}, "
                           f"test {test}")

    def _conflict(self, demo: DemonstrationInput) -> str:
        """
        Return why ``demo`` reuses a stored id for other content ("" when it does not).

        A re-delivery of the same content is no conflict (the session ignores it).
        """
        demo_id = demo.demonstration_id
        if demo_id not in self.store:
            return ""
        if self.contents is None:       # built once, on the first known id
            self.contents = {d.demonstration_id: hash(content_key(d)) for d in self.store}
        if self.contents.get(demo_id) == hash(content_key(demo)):
            return ""
        stored = self.store.get(demo_id)
        difference = content_difference(stored, demo)
        if not difference:
            return ""
        return (f"demonstration {demo_id} is already stored with different content "
                f"({difference}); refused: the one from {demo.instructor or '(unnamed)'} in "
                f"scene {demo.scene_id or '(none)'} ({len(demo.rows)} instances); stored: "
                f"the one from {stored.instructor or '(unnamed)'} in scene "
                f"{stored.scene_id or '(none)'} ({len(stored.rows)} instances)")

    def _publish(self) -> None:
        """
        Publish the session's model carrying its open question, then the history it changed.

        The question is published first, on ``question``.
        """
        question_id = self._offer_question()
        if self.session.update is not None:
            msg = update_to_msg(self.session.update, strategy=self.session.strategy,
                                revision=0,
                                last_demonstration_id=self.session.last_demonstration_id)
            msg.open_question_id = question_id
            msg.session_id = self.session_id
            msg.revision = self._revision(msg)
            msg.header = Header(stamp=self.get_clock().now().to_msg())
            self.model_pub.publish(msg)
            self.models_pub.publish(msg)
        self._publish_history()

    def _revision(self, msg: TaskModel) -> int:
        """
        Return the revision of model ``msg`` (revision 0, no header), stored before publishing.

        The counter lives in the store, so a restarted learner goes on counting; the model
        published last keeps its revision when it is published again unchanged (a restart
        republishing it), so the executor knows it executed it already.
        """
        # Not the CDR bytes: their padding is not always the same for the same message.
        plain = json.dumps(message_to_ordereddict(msg), default=str)
        fingerprint = hashlib.sha256(plain.encode()).hexdigest()
        last, published = self.store.model_revision()
        if fingerprint == published:
            return last
        self.store.set_model_revision(last + 1, fingerprint)
        return last + 1

    def _publish_history(self) -> None:
        msg = history_to_msg(self.session.history())
        msg.header = Header(stamp=self.get_clock().now().to_msg())
        msg.session_id = self.session_id     # another graph's console never shows it
        self.history_pub.publish(msg)

    # ---------------------------------------------------------------- questions
    def _offer_question(self) -> str:
        """
        Publish the session's open question unless it already is the published one.

        Return its id ("" for none).
        """
        msg = question_to_msg(self.session.question)
        msg.session_id = self.session_id     # another graph's instructor never answers it
        shown = self.published_question
        if shown is None or (shown.question_id, shown.text) != (msg.question_id, msg.text):
            if msg.question_id:
                self.get_logger().info(f"asking {msg.question_id}: {msg.text}")
            msg.header = Header(stamp=self.get_clock().now().to_msg())
            self.published_question = msg
            self.question_pub.publish(msg)
        return msg.question_id

    def _on_answer(self, request, response):
        if why := refused_request(self.health, self.session_id, request, "answer request"):
            response.accepted, response.message = False, why   # another graph's question
            return response
        with self.lock:
            return self._answer(request, response)

    def _answer(self, request, response):
        try:
            _, response.message = self.session.answer(request.question_id, request.answer)
        except (QuestionError, ValueError) as err:
            response.accepted, response.message = False, str(err)
            self.health.report(WARN, request.question_id, f"answer refused: {err}")
            return response
        self._publish()   # the next revision, with the next question or none
        response.accepted = True
        self.health.report(OK, request.question_id, response.message)
        return response

    def _on_retract(self, request, response):
        if why := refused_request(self.health, self.session_id, request, "retract request"):
            response.accepted, response.message = False, why   # nothing retracted
            return response
        with self.lock:
            return self._retract(request, response)

    def _retract(self, request, response):
        try:
            changed, response.message = self.session.retract(
                request.demonstration_id, request.block_id, restore=request.restore)
        except RetractionError as err:
            response.accepted, response.message = False, str(err)
            self.health.report(WARN, request.demonstration_id, f"refused: {err}")
            return response
        if changed:
            self._publish()   # the model relearnt without (or with) it, and the history
        response.accepted = True
        self.health.report(OK, request.demonstration_id, response.message)
        return response

    # --------------------------------------------------------------- parameters
    def _on_parameters(self, changed) -> None:
        """Act on committed changes (the values were checked in on-set)."""
        with self.lock:
            self._apply_parameters({p.name for p in changed})

    def _apply_parameters(self, names: set[str]) -> None:
        if "strategy" in names:
            strategy = self.get_parameter("strategy").value
            self.session.rebuild(strategy)
            self._publish()
            if self.session_id:
                session_folders.record_start(self.session_id, strategy=strategy)
            self.health.report(OK, "", f"strategy set to '{strategy}'")
        if "deadline_ms" in names:
            self.session.set_deadline(_seconds(self.get_parameter("deadline_ms").value))
        if names & {"ask_features", "ask_suspects", "max_questions"}:
            # A question opened or withdrawn is a new model revision (the model says
            # whether a question is open), so the executor acts on a withdrawn one at once.
            if self.session.set_policy(self._policy()):
                self._publish()

    def close(self) -> None:
        self.store.close()


def main(args=None) -> int:
    # Demonstrations in one thread, services and parameters in another (and a spare).
    return spin_node(LearnerNode, args, threads=3)


if __name__ == "__main__":
    sys.exit(main())
