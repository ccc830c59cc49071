"""Starting the teaching graph's nodes as real processes, and talking to them."""
from __future__ import annotations

from pathlib import Path
import re
import subprocess
import time

import pytest

REPO = Path(__file__).resolve().parents[2]
INSTALL = REPO / "ros2_ws" / "install"
PARAMS = REPO / "ros2_ws" / "src" / "pbd_sim" / "config" / "pbd.yaml"
# The installed console script (the session-wide pbd_exe fixture's): ./pbd runs the same
# after checking the set-up, which a test that calls it twenty times pays twenty times.
PBD = INSTALL / "pbd_tools" / "lib" / "pbd_tools" / "pbd"


def run_pbd(*args, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``pbd ARGS`` (the installed one) to its end; its output is captured as text."""
    return subprocess.run([str(PBD), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def node_command(pkg: str, exe: str, **params) -> list[str]:
    """Return the command ``ros2 run PKG EXE`` runs, in namespace /pbd with the graph's YAML."""
    cmd = [str(INSTALL / pkg / "lib" / pkg / exe), "--ros-args", "-r", "__ns:=/pbd",
           "--params-file", str(PARAMS)]
    for name, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        cmd += ["-p", f"{name}:={text}"]
    return cmd


# The instructor's printed exchange about a placement, in both wordings of
# pbd_learner.questions.placement_question_text: one suspect, or a tie naming its rivals.
_ASKED_ALONE = re.compile(r"(question-\d{3}): In demonstration (\S+) you put (b\d) on (p\d); "
                          r"everything else says (p\d)\. Was that a mistake\? "
                          r"(mistake|intended)")
_ASKED_IN_A_TIE = re.compile(r"(question-\d{3}): One of these placements is wrong: in "
                             r"demonstration (\S+) you put (b\d) on (p\d) \(everything else "
                             r"says (p\d)\).*? Was it \3 on \4 in \2\? (mistake|intended)")


def placement_questions(output: str) -> list[tuple[str, str, str, str, str, str]]:
    """Return (question id, demonstration, block, place, suggested, answer) as printed."""
    return _ASKED_ALONE.findall(output) + _ASKED_IN_A_TIE.findall(output)


def wait_until(condition, timeout: float = 60.0, what: str = "condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"{what} did not happen within {timeout} s")


class GraphClient:
    """A test-side rclpy node that keeps the newest message of the graph's topics."""

    def __init__(self, ros_node, spin_until):
        from pbd_tools import graph
        from pbd_tools.qos import profile
        from pbd_msgs.msg import Demonstration, ExecutionReport, NodeStatus, TaskModel

        self.node, self.spin_until = ros_node, spin_until
        self.models: list = []
        self.statuses: list = []
        self.executions: list = []
        self.demo_pub = ros_node.create_publisher(
            Demonstration, graph.DEMONSTRATIONS.path, profile(graph.DEMONSTRATIONS))
        # The learner checks demonstrations against the observer's declared schema (and
        # holds them until there is one): declare it, as the observer does, for the tests
        # that run a learner without an observer.
        from pbd_learner.nodes.schema_msgs import schema_to_msg
        from pbd_msgs.msg import FeatureSchema
        from pbd_sim.nodes.observer_node import matching_schema

        self.schema_pub = ros_node.create_publisher(FeatureSchema, graph.SCHEMA.path,
                                                    profile(graph.SCHEMA))
        self.schema_pub.publish(schema_to_msg(matching_schema()))
        # Deep reader queues: the test must see every sample, not just the newest.
        ros_node.create_subscription(TaskModel, graph.MODEL.path, self.models.append,
                                     profile(graph.MODEL, 100))
        ros_node.create_subscription(NodeStatus, graph.STATUS.path, self.statuses.append,
                                     profile(graph.STATUS, 100))
        ros_node.create_subscription(ExecutionReport, graph.EXECUTIONS.path,
                                     self.executions.append, profile(graph.EXECUTIONS, 100))

    def wait_model(self, test, timeout: float = 60.0, what: str = "model"):
        ok = self.spin_until(lambda: any(test(m) for m in self.models), timeout)
        assert ok, f"no {what} within {timeout} s; models seen: " \
                   f"{[(m.revision, m.demonstrations, list(m.subset)) for m in self.models]}"
        return [m for m in self.models if test(m)][-1]

    def wait_status(self, test, timeout: float = 30.0):
        ok = self.spin_until(lambda: any(test(s) for s in self.statuses), timeout)
        assert ok, f"no such status; seen: {[(s.level, s.message) for s in self.statuses]}"
        return [s for s in self.statuses if test(s)][-1]

    def call(self, srv_type, name: str, request, timeout: float = 60.0,
             resend_every: float | None = None):
        """
        Call a service and return its answer; AssertionError when none comes in ``timeout``.

        ``resend_every``: send the request again every that many seconds while it is not
        answered, for a request its server answers once (a request id, or a verdict given
        again): right after a server restarts, a request can go to the dead server DDS
        still lists, or reach the new one before it has matched the caller.
        """
        client = self.node.create_client(srv_type, name)
        end = time.monotonic() + timeout
        try:
            assert self.spin_until(client.service_is_ready, timeout), f"{name} not available"
            while True:
                future = client.call_async(request)
                left = end - time.monotonic()
                if self.spin_until(future.done, min(left, resend_every or left)):
                    return future.result()
                assert time.monotonic() < end, f"{name} did not answer within {timeout} s"
                client.remove_pending_request(future)
        finally:
            self.node.destroy_client(client)


@pytest.fixture(scope="module")
def graph_client(ros_node):
    return GraphClient(ros_node, ros_node.spin_until)


def demonstration_msg(demo_id: str, record: dict):
    """
    Make a Demonstration message from a ``{"features", "instances", "labels"}`` record.

    When the record has them, each instance's ``blocks`` and ``places`` too.
    """
    from pbd_msgs.msg import Demonstration, Instance

    n = len(record["labels"])
    blocks, places = record.get("blocks", [""] * n), record.get("places", [""] * n)
    return Demonstration(demonstration_id=demo_id, scene_id=record.get("scene_id", ""),
                         instructor="test", feature_names=list(record["features"]),
                         instances=[Instance(block_id=b, place_id=q,
                                             values=[str(v) for v in row], label=int(label))
                                    for row, label, b, q in zip(record["instances"],
                                                                record["labels"], blocks, places)])


def judging_graph(spawn, database):
    """
    Start a world, an executor without the arm and an ``exact`` learner on a fresh ``database``.

    The three nodes of a judged execution (no arm: faster, the same decisions). Returns the
    learner's child process once the world and the learner are ready.
    """
    world = spawn(node_command("pbd_sim", "world"))
    spawn(node_command("pbd_sim", "executor", use_arm=False))
    learner = spawn(node_command("pbd_learner", "learner", database=database,
                                 fresh_start=True, strategy="exact"))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")
    return learner


def fresh_learner_taught(spawn, graph_client, database, demonstrations):
    """
    Start a learner on a fresh ``database`` and teach it ``demonstrations``.

    ``demonstrations`` is a list of ``(id, record)`` pairs, published in order. Returns the
    learner's child process and its model of the last demonstration.
    """
    learner = spawn(node_command("pbd_learner", "learner", database=database, fresh_start=True))
    learner.wait_for_output("stored demonstrations")
    for demo_id, record in demonstrations:
        graph_client.demo_pub.publish(demonstration_msg(demo_id, record))
    last = demonstrations[-1][0]
    return learner, graph_client.wait_model(lambda m: m.last_demonstration_id == last)


def task_records(n: int, seed: int = 7, *, mistakes: int = 0, within: int = 4):
    """
    ``n`` demonstrations of task1 by the random instructor.

    With ``mistakes``, that many blocks put on a wrong place among the first ``within``
    (then also returns the :class:`pbd_sim.errors.PlacementErrors` that knows which).
    """
    import numpy as np
    from pbd_sim.errors import PlacementErrors
    from pbd_sim.instructors import RandomInstructor
    from pbd_sim.matching_task import PAPER_TASK, demonstrate, demonstration_record

    instructor = RandomInstructor(PAPER_TASK, np.random.default_rng(seed))
    errors = PlacementErrors(np.random.default_rng([seed, 1]), mistakes=mistakes, within=within)
    records = []
    for i in range(n):
        scene = instructor.next_scene()
        moves = errors.apply(scene, demonstrate(scene, PAPER_TASK), i)
        records.append(demonstration_record(scene, PAPER_TASK, moves))
    return (records, errors) if mistakes else records


@pytest.fixture(scope="module")
def history(ros_node) -> list:
    """Every /pbd/history message the module's test node receives, in order."""
    from pbd_msgs.msg import DemonstrationHistory
    from pbd_tools import graph
    from pbd_tools.qos import profile

    seen: list = []
    ros_node.create_subscription(DemonstrationHistory, graph.HISTORY.path, seen.append,
                                 profile(graph.HISTORY))
    return seen
