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
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Header

from pbd_msgs.msg import Demonstration, NodeStatus, TaskModel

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

        self.model_pub = self.create_publisher(TaskModel, graph.MODEL, graph.latched())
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

        self.create_subscription(Demonstration, graph.DEMONSTRATIONS, self._on_demonstration,
                                 graph.latched(graph.DEMONSTRATION_HISTORY))
        self.get_logger().info(
            f"strategy '{strategy}', {len(self.store)} stored demonstrations "
            f"({self.store.path})")

    # ----------------------------------------------------------------- learning
    def _rebuild(self, strategy: str) -> IncrementalLearner:
        """A learner fed every stored demonstration; publishes its model if any."""
        stored = list(self.store)
        learner = IncrementalLearner.replay(
            [(d.feature_names, d.rows, d.labels) for d in stored], strategy)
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
        self.revision += 1
        msg = update_to_msg(learner.last, strategy=learner.strategy_name,
                            revision=self.revision, last_demonstration_id=self._last_id)
        msg.header = Header(stamp=self.get_clock().now().to_msg())
        self.model_pub.publish(msg)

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
