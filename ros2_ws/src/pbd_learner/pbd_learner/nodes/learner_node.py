"""The learner node: incremental feature set refinement on every demonstration.

Subscribes ``demonstrations`` (latched history, so a restarted learner is re-sent what it
missed), stores each accepted demonstration in SQLite before publishing, and publishes
the promising subset and its decision tree on ``model`` (latched). On start it replays
the stored demonstrations and republishes the same model. Rejected input (a malformed
demonstration, an unknown strategy) is logged, reported on ``status`` and changes nothing.

Parameters
----------
strategy : str, default "paper"
    The refinement strategy (``pbd learn --help`` lists them); changing it at run time
    relearns from every stored demonstration.
database : str, default "~/.ros/pbd/learner.sqlite3"
    Where accepted demonstrations are kept; ":memory:" keeps nothing across restarts.
fresh_start : bool, default False
    Forget the stored demonstrations when the node starts (a new teaching session).
ask_features : bool, default False
    While the demonstrations leave several subsets possible (strategies that report
    ``alternatives`` and take answers: ``exact``), ask the instructor on
    ``feature_question`` whether the feature that splits them most evenly matters; the
    answer, given through ``answer_feature_question`` (``pbd answer``, or the scripted
    instructor with ``answer_questions:=true``), is used at once and stored with the
    demonstrations. An empty question means none is open. Turning it off withdraws an
    open question (the model is republished with none open, so the executor acts).
max_questions : int, default 2
    At most this many questions after each demonstration (as in the experiments'
    ``exact+active+ask`` learner), so a session cannot ask forever; 0 asks none.

Feature questions and the model
-------------------------------
The question is decided *before* the model is published, and the model carries its id
(``TaskModel.open_question_id``; empty: none open), so a reader of ``model`` alone knows
whether the learner still waits for an answer: the robot asks before it acts, and the
executor executes only a model with no open question. An accepted answer publishes a
new model revision for the same demonstration (same ``last_demonstration_id``) that
carries the next question or none. The question is published on ``feature_question``
before the model that names it.
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header

from pbd_msgs.msg import Demonstration, FeatureQuestion, NodeStatus, TaskModel
from pbd_msgs.srv import AnswerFeatureQuestion

from ..active import choose_feature_question
from ..dataset import DatasetError
from ..demonstration_store import DemonstrationStore
from ..refinement import IncrementalLearner
from ..strategy import available_strategies, make_strategy
from . import graph
from .conversions import demonstration_arrays, update_to_msg
from .spin import spin_node


class LearnerNode(Node):

    def __init__(self, **kwargs):
        super().__init__("learner", **kwargs)
        self.declare_parameter("strategy", "paper", ParameterDescriptor(
            description="refinement strategy: " + ", ".join(available_strategies())))
        self.declare_parameter("database", "~/.ros/pbd/learner.sqlite3", ParameterDescriptor(
            description="SQLite file of accepted demonstrations (':memory:' for none)",
            read_only=True))
        self.declare_parameter("fresh_start", False, ParameterDescriptor(
            description="forget the stored demonstrations on start", read_only=True))
        self.declare_parameter("ask_features", False, ParameterDescriptor(
            description="ask whether a feature matters while several subsets fit"))
        self.declare_parameter("max_questions", 2, ParameterDescriptor(
            description="at most this many feature questions after each demonstration",
            integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)]))

        self.model_pub = self.create_publisher(TaskModel, graph.MODEL, graph.latched())
        self.question_pub = self.create_publisher(FeatureQuestion, graph.FEATURE_QUESTION,
                                                  graph.latched())
        self.question: FeatureQuestion | None = None
        self.status_pub = self.create_publisher(NodeStatus, graph.STATUS, graph.latched(20))

        self.store = DemonstrationStore(self.get_parameter("database").value)
        if self.get_parameter("fresh_start").value:
            self.store.clear()
        strategy = self.get_parameter("strategy").value
        try:
            make_strategy(strategy)
        except ValueError as err:
            # A wrong parameter must not stop the node: fall back and say so.
            self._report(NodeStatus.ERROR, "", f"{err}; using 'paper'")
            strategy = "paper"
            self.set_parameters([Parameter("strategy", value=strategy)])
        self.revision = 0
        self.learner = self._rebuild(strategy)
        if self.learner.last is not None:
            self._report(NodeStatus.OK, self._last_id,
                         f"restored {len(self.store)} demonstrations: subset "
                         f"{list(self.learner.last.subset)}")
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # After a change is in effect (ask_features, max_questions): ask (or withdraw) anew.
        self.add_post_set_parameters_callback(lambda params: self._reconsider_question())

        self.create_subscription(Demonstration, graph.DEMONSTRATIONS, self._on_demonstration,
                                 graph.latched(graph.DEMONSTRATION_HISTORY))
        self.create_service(AnswerFeatureQuestion, graph.ANSWER_FEATURE_QUESTION, self._on_answer)
        if self.question is None:   # no model yet: say that no question is open
            self._offer(self._question(self.learner))
        self.get_logger().info(
            f"strategy '{strategy}', {len(self.store)} stored demonstrations "
            f"({self.store.path})")

    # ----------------------------------------------------------------- learning
    def _rebuild(self, strategy: str) -> IncrementalLearner:
        """A learner fed every stored demonstration and answer, in their order; publishes
        its model if any. Answers are skipped by strategies that take none."""
        stored = list(self.store)
        answers_after: dict[int, list[tuple[str, bool]]] = {}
        for n, feature, matters in self.store.answers():
            answers_after.setdefault(n, []).append((feature, matters))
        learner = IncrementalLearner(strategy)
        takes_answers = hasattr(learner.strategy, "tell")
        for n, d in enumerate(stored, start=1):
            learner.add_demonstration(d.feature_names, d.rows, d.labels)
            for feature, matters in answers_after.get(n, []) if takes_answers else []:
                learner.tell(feature, matters)
        self._last_id = stored[-1].demonstration_id if stored else ""
        if learner.last is not None:
            self._publish(learner)
        return learner

    def _on_demonstration(self, msg: Demonstration) -> None:
        demo_id = msg.demonstration_id
        if not demo_id:
            self._report(NodeStatus.ERROR, "", "demonstration without an id ignored")
            return
        if demo_id in self.store:
            self.get_logger().debug(f"demonstration {demo_id} already learnt")
            return
        names, rows, labels = demonstration_arrays(msg)
        try:
            update = self.learner.add_demonstration(names, rows, labels)
        except DatasetError as err:
            self._report(NodeStatus.ERROR, demo_id, f"demonstration {demo_id} rejected: {err}")
            return
        self.store.add(demo_id, names, rows, labels)
        self._last_id = demo_id
        self._publish(self.learner)
        test = "-" if update.test_accuracy is None else f"{update.test_accuracy:.2f}"
        self._report(NodeStatus.OK, demo_id,
                     f"demonstration {update.demonstration}: subset {list(update.subset)}, "
                     f"train {update.train_accuracy:.2f}, test {test}")

    def _publish(self, learner: IncrementalLearner) -> None:
        """Publish the model of ``learner`` carrying its open question (decided first, and
        published on ``feature_question`` before the model that names it)."""
        question = self._question(learner)
        self._offer(question)
        self.revision += 1
        msg = update_to_msg(learner.last, strategy=learner.strategy_name,
                            revision=self.revision, last_demonstration_id=self._last_id)
        msg.open_question_id = question.question_id
        msg.header = Header(stamp=self.get_clock().now().to_msg())
        self.model_pub.publish(msg)

    # ---------------------------------------------------------- feature questions
    def _question(self, learner: IncrementalLearner) -> FeatureQuestion:
        """The question that splits the candidate subsets of ``learner`` best, or one with
        an empty id (none open): asking is off, the strategy takes no answers, one subset
        fits, no feature splits them, or ``max_questions`` were answered since the last
        demonstration."""
        update = learner.last
        answers = self.store.answers()
        since_demonstration = sum(n == len(self.store) for n, _, _ in answers)
        feature = None
        if (self.get_parameter("ask_features").value and update is not None
                and update.alternatives and hasattr(learner.strategy, "tell")
                and since_demonstration < self.get_parameter("max_questions").value):
            feature = choose_feature_question([update.subset, *update.alternatives],
                                              learner.data.feature_names,
                                              {f for _, f, _ in answers})
        if feature is None:
            return FeatureQuestion(reason="no open question")
        n = len(update.alternatives) + 1
        return FeatureQuestion(
            question_id=f"question-{len(answers) + 1:03d}", feature=feature,
            reason=f"{n} subsets fit every demonstration; the answer about {feature} "
                   f"tells them apart best")

    def _same_question(self, question: FeatureQuestion) -> bool:
        return (self.question is not None and self.question.question_id == question.question_id
                and self.question.feature == question.feature)

    def _offer(self, question: FeatureQuestion) -> None:
        """Make ``question`` the open one (publish it) unless it already is."""
        if self._same_question(question):
            return
        if question.question_id:
            self.get_logger().info(f"asking {question.question_id}: does {question.feature} matter?")
        question.header = Header(stamp=self.get_clock().now().to_msg())
        self.question = question
        self.question_pub.publish(question)

    def _reconsider_question(self) -> None:
        """After a parameter change: a question opened or withdrawn is a new model
        revision (the model says whether a question is open), so the executor acts on a
        withdrawn question at once."""
        if self.learner.last is None:
            self._offer(self._question(self.learner))
        elif not self._same_question(self._question(self.learner)):
            self._publish(self.learner)

    def _on_answer(self, request, response):
        open_q = self.question
        if open_q is None or not open_q.question_id or request.question_id != open_q.question_id:
            response.accepted = False
            response.message = (f"no open question {request.question_id or '(empty id)'}"
                                + (f" (open: {open_q.question_id})" if open_q and open_q.question_id
                                   else " (none is open)"))
            return response
        try:
            update = self.learner.tell(open_q.feature, request.matters)
        except ValueError as err:
            response.accepted, response.message = False, str(err)
            return response
        self.store.add_answer(open_q.feature, request.matters)
        self._publish(self.learner)   # the next revision, with the next question or none
        response.accepted = True
        response.message = (f"{open_q.feature} {'matters' if request.matters else 'does not matter'}"
                            f": subset [{', '.join(update.subset)}], {len(update.alternatives)} "
                            f"alternatives left")
        self._report(NodeStatus.OK, open_q.question_id, response.message)
        return response

    # --------------------------------------------------------------- parameters
    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "strategy":
                try:
                    make_strategy(p.value)
                except (ValueError, TypeError) as err:
                    self._report(NodeStatus.ERROR, "", f"strategy refused: {err}")
                    return SetParametersResult(successful=False, reason=str(err))
                self.learner = self._rebuild(p.value)   # publishes its model and question
                self._report(NodeStatus.OK, "", f"strategy set to '{p.value}'")
        return SetParametersResult(successful=True)

    def _report(self, level: int, subject: str, message: str) -> None:
        # One call site per severity: rclpy refuses a call site whose severity changes.
        if level == NodeStatus.ERROR:
            self.get_logger().error(message)
        elif level == NodeStatus.WARN:
            self.get_logger().warning(message)
        else:
            self.get_logger().info(message)
        self.status_pub.publish(NodeStatus(
            header=Header(stamp=self.get_clock().now().to_msg()), node=self.get_fully_qualified_name(),
            level=level, subject=subject, message=message))


    def close(self) -> None:
        self.store.close()

def main(args=None) -> int:
    return spin_node(LearnerNode, args)


if __name__ == "__main__":
    sys.exit(main())
