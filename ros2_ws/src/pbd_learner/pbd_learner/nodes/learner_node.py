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
    answer, given through ``answer_feature_question`` (``pbd answer``), is used at once
    and stored with the demonstrations. An empty question means none is open.
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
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
        # After a change is in effect (strategy, ask_features): ask (or withdraw) anew.
        self.add_post_set_parameters_callback(lambda params: self._ask())

        self.create_subscription(Demonstration, graph.DEMONSTRATIONS, self._on_demonstration,
                                 graph.latched(graph.DEMONSTRATION_HISTORY))
        self.create_service(AnswerFeatureQuestion, graph.ANSWER_FEATURE_QUESTION, self._on_answer)
        self._ask()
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
        self._ask()
        test = "-" if update.test_accuracy is None else f"{update.test_accuracy:.2f}"
        self._report(NodeStatus.OK, demo_id,
                     f"demonstration {update.demonstration}: subset {list(update.subset)}, "
                     f"train {update.train_accuracy:.2f}, test {test}")

    def _publish(self, learner: IncrementalLearner) -> None:
        self.revision += 1
        msg = update_to_msg(learner.last, strategy=learner.strategy_name,
                            revision=self.revision, last_demonstration_id=self._last_id)
        msg.header = Header(stamp=self.get_clock().now().to_msg())
        self.model_pub.publish(msg)

    # ---------------------------------------------------------- feature questions
    def _ask(self) -> None:
        """Publish the question that splits the candidate subsets best, or "none open"."""
        update = self.learner.last
        answers = self.store.answers()
        feature = None
        if (self.get_parameter("ask_features").value and update is not None
                and update.alternatives and hasattr(self.learner.strategy, "tell")):
            feature = choose_feature_question([update.subset, *update.alternatives],
                                              self.learner.data.feature_names,
                                              {f for _, f, _ in answers})
        if feature is None:
            question = FeatureQuestion(reason="no open question")
        else:
            n = len(update.alternatives) + 1
            question = FeatureQuestion(
                question_id=f"question-{len(answers) + 1:03d}", feature=feature,
                reason=f"{n} subsets fit every demonstration; the answer about {feature} "
                       f"tells them apart best")
            self.get_logger().info(f"asking {question.question_id}: does {feature} matter?")
        if self.question is not None and self.question.question_id == question.question_id \
                and self.question.feature == question.feature:
            return
        question.header = Header(stamp=self.get_clock().now().to_msg())
        self.question = question
        self.question_pub.publish(question)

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
        self._publish(self.learner)
        response.accepted = True
        response.message = (f"{open_q.feature} {'matters' if request.matters else 'does not matter'}"
                            f": subset [{', '.join(update.subset)}], {len(update.alternatives)} "
                            f"alternatives left")
        self._report(NodeStatus.OK, open_q.question_id, response.message)
        self._ask()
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
                self.learner = self._rebuild(p.value)
                self._report(NodeStatus.OK, "", f"strategy set to '{p.value}'")
                self.question = None   # asked again once the change is in effect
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
