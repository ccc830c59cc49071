"""
A seeded fuzz of the running graph from a raw rclpy client.

560 malformed messages (demonstrations, judgments, schemas) and service calls (answer,
retract, judge, finish, reset, place) with garbage ids, wrong lengths, nan, huge strings.

Against real world, observer, learner, proposer and executor processes: none crashes,
every refused call says so (and the learner's answer and retraction refusals are on
/pbd/status too), every refused message is reported on /pbd/status with its reason
(learner: demonstrations, schemas; executor: judgments), and the learner's state is
unchanged (its stored demonstrations and model), so a real demonstration afterwards is
learnt. The world is only sent requests it must refuse
(unknown blocks and places, scenes that are not scenes), whatever it is busy with.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import demonstration_msg, node_command, task_records
from malformed import malformed, MUTATIONS, StatusWatch, under_id
from pbd_tools.bounded import ID_CHARS

SEED = 1414
ROUNDS, PER_ROUND = 56, 10         # 560 messages and calls
MAX_INSTANCES = 100
LEARNER, EXECUTOR = "/pbd/learner", "/pbd/executor"


@pytest.fixture(scope="module")
def nodes(module_spawn, tmp_path_factory):
    db = tmp_path_factory.mktemp("fuzz") / "demos.sqlite3"
    children = {
        "world": module_spawn(node_command("pbd_sim", "world", image_width=0, image_height=0)),
        "observer": module_spawn(node_command("pbd_sim", "observer")),
        "learner": module_spawn(node_command("pbd_learner", "learner", database=db,
                                             fresh_start=True, max_instances=MAX_INSTANCES)),
        "proposer": module_spawn(node_command("pbd_sim", "proposer",
                                              max_instances=MAX_INSTANCES)),
        "executor": module_spawn(node_command("pbd_sim", "executor", auto_execute=False,
                                              use_arm=False)),
    }
    children["learner"].wait_for_output("stored demonstrations")
    return children


def garbage(rng) -> str:
    """Make a string no node knows: empty, unicode, numbers that are not, or huge."""
    kind = int(rng.integers(6))
    return ["", "ünïcødé-✓-" + str(rng.integers(1e9)), "nan", "-inf",
            "x" * int(rng.integers(1000, 20_000)), f"id-{rng.integers(1e12)}\n\t;DROP"][kind]


class Fuzz:
    """Makes one malformed message or call at a time; records what must come back."""

    def __init__(self, client, good, stored_id, rng):
        from pbd_msgs.msg import Demonstration, FeatureSchema, Judgment
        from pbd_msgs.srv import (AnswerQuestion, FinishDemonstration, Judge, PlaceBlock,
                                  ResetScene, RetractDemonstration)
        from pbd_tools import graph
        from pbd_tools.qos import profile

        self.client, self.good, self.stored_id, self.rng = client, good, stored_id, rng
        node = client.node
        self.judgment_pub = node.create_publisher(Judgment, graph.JUDGMENTS.path,
                                                  profile(graph.JUDGMENTS))
        self.schema_pub = node.create_publisher(FeatureSchema, graph.SCHEMA.path,
                                                profile(graph.SCHEMA))
        self.clients = {srv: node.create_client(srv, service.path) for srv, service in (
            (AnswerQuestion, graph.ANSWER_QUESTION), (RetractDemonstration,
                                                      graph.RETRACT_DEMONSTRATION),
            (Judge, graph.JUDGE), (FinishDemonstration, graph.OBSERVER_FINISH),
            (ResetScene, graph.WORLD_RESET), (PlaceBlock, graph.WORLD_PLACE))}
        self.Demonstration = Demonstration
        self.count = 0
        self.kinds: dict[str, int] = {}

    def ready(self) -> bool:
        return all(c.service_is_ready() for c in self.clients.values())

    def send_round(self, n: int) -> list:
        """
        Send ``n`` things; each gives a ("status", ...) or a ("call", ...) tuple.

        ("status", node, subject, words) or ("call", future, what, the status it must
        bring or None).

        At most one schema per round: ``schema`` is latched with depth 1, so of two sent
        at once only the newer need arrive (the newest declaration is all that counts).
        """
        self.schema_sent = False
        return [self.one() for _ in range(n)]

    def one(self):
        self.count += 1
        roll = self.rng.random()
        kind = ("demonstration" if roll < 0.5 else "judgment" if roll < 0.58 else
                "schema" if roll < 0.64 and not self.schema_sent else "call")
        if kind == "demonstration":
            return self._demonstration()
        if kind == "judgment":
            return self._judgment()
        if kind == "schema":
            return self._schema()
        return self._call()

    def _tally(self, what: str) -> None:
        self.kinds[what] = self.kinds.get(what, 0) + 1

    def _demonstration(self):
        rng = self.rng
        demo_id = f"fuzz-{self.count}" + (garbage(rng) if rng.random() < 0.2 else "")
        choice = int(rng.integers(len(MUTATIONS) + 2))
        if choice == len(MUTATIONS):
            self._tally("demonstration:known id")
            msg = under_id(self.good, self.stored_id)
            msg.scene_id = f"stray-{self.count}"
            self.client.demo_pub.publish(msg)
            return ("status", LEARNER, self.stored_id, "already stored with different content")
        if choice == len(MUTATIONS) + 1:
            self._tally("demonstration:too many")
            msg = copy.deepcopy(self.good)
            msg.demonstration_id = demo_id
            n = MAX_INSTANCES + int(rng.integers(1, 50))
            msg.instances = [copy.deepcopy(msg.instances[i % len(msg.instances)])
                             for i in range(n)]
            self.client.demo_pub.publish(msg)
            return ("status", LEARNER, demo_id, f"more than max_instances ({MAX_INSTANCES})")
        name = list(MUTATIONS)[choice]
        self._tally(f"demonstration:{name}")
        msg, words = malformed(self.good, name, demo_id, rng)
        if len(demo_id) > ID_CHARS:     # refused for its id before anything else
            words = f"longer than {ID_CHARS} characters"
        self.client.demo_pub.publish(msg)
        return ("status", LEARNER, demo_id, words)

    def _judgment(self):
        from pbd_msgs.msg import Correction, Judgment

        self._tally("judgment")
        execution_id = f"exec-fuzz-{self.count}" + garbage(self.rng)
        self.judgment_pub.publish(Judgment(
            execution_id=execution_id, correct=bool(self.rng.integers(2)),
            comment=garbage(self.rng),
            corrections=[Correction(block_id=garbage(self.rng), place_id=garbage(self.rng))
                         for _ in range(int(self.rng.integers(3)))]))
        return ("status", EXECUTOR, execution_id, "judgment refused: unknown execution id")

    def _schema(self):
        from pbd_learner.nodes.schema_msgs import schema_to_msg
        from pbd_msgs.msg import FeatureDomain
        from pbd_sim.nodes.observer_node import matching_schema

        self._tally("schema")
        self.schema_sent = True
        msg = schema_to_msg(matching_schema())
        msg.schema_id = f"fuzz-schema-{self.count}"
        how = int(self.rng.integers(4))
        if how == 0:
            msg.domains = msg.domains[:int(self.rng.integers(len(msg.domains)))]
        elif how == 1:
            msg.feature_names = list(msg.feature_names[:-1]) + [msg.feature_names[0]]
            msg.domains[-1].name = msg.feature_names[0]
        elif how == 2:
            msg.domains[int(self.rng.integers(30))].values = ["nan", "1"]
        else:
            msg.feature_names.append("object.stray")
            msg.domains.append(FeatureDomain(name="object.stray", values=[]))
        self.schema_pub.publish(msg)
        return ("status", LEARNER, msg.schema_id, "schema refused")

    def _call(self):
        from pbd_msgs.msg import Attribute, SceneObject
        from pbd_msgs.srv import (AnswerQuestion, FinishDemonstration, Judge, PlaceBlock,
                                  ResetScene, RetractDemonstration)

        rng, g = self.rng, lambda: garbage(self.rng)
        which = int(rng.integers(6))
        report = None    # the learner reports its refusals (WARN); the others answer them
        if which == 0:
            srv, request = AnswerQuestion, AnswerQuestion.Request(
                question_id=g(), answer=str(rng.choice(["yes", "no", "mistake", g()])))
            report = (LEARNER, request.question_id, "answer refused: no open question")
        elif which == 1:
            # Unknown ids, an unknown block of the stored one, or restoring what was never
            # retracted: all refused.
            demo_id = self.stored_id if rng.random() < 0.4 else g()
            block = g() if demo_id != self.stored_id or rng.random() < 0.5 else ""
            srv, request = RetractDemonstration, RetractDemonstration.Request(
                demonstration_id=demo_id, block_id=block,
                restore=(block == "" or bool(rng.integers(2))))
            report = (LEARNER, demo_id, "refused: ")
        elif which == 2:
            srv, request = Judge, Judge.Request(execution_id=g(), correct=bool(rng.integers(2)),
                                                comment=g())
        elif which == 3:
            srv, request = FinishDemonstration, FinishDemonstration.Request(
                instructor=g(), request_id=g())
        elif which == 4:
            bad = SceneObject(id=g(), kind=int(rng.integers(256)),
                              attributes=[Attribute(name=g(), value=g())
                                          for _ in range(int(rng.integers(3)))])
            request = ResetScene.Request(use_given_scene=True, request_id=g(), requester=g())
            request.scene.scene_id = g()
            request.scene.blocks = [bad] * int(rng.integers(1, 4))
            srv = ResetScene
        else:
            srv, request = PlaceBlock, PlaceBlock.Request(
                block_id=g(), place_id=g(), placed_by=g(), use_arm=bool(rng.integers(2)),
                request_id=g(), requester=g())
        self._tally(f"call:{srv.__name__}")
        return ("call", self.clients[srv].call_async(request), srv.__name__, report)


def refused(name: str, response) -> bool:
    if name in ("AnswerQuestion", "RetractDemonstration", "Judge"):
        return not response.accepted and bool(response.message)
    return not response.success and bool(response.message)


def test_a_seeded_fuzz_changes_nothing_and_crashes_nothing(nodes, graph_client, ros_node):
    from pbd_msgs.msg import DemonstrationHistory
    from pbd_tools import graph
    from pbd_tools.health import SUBJECT_CHARS
    from pbd_tools.qos import profile

    history: list = []
    ros_node.create_subscription(DemonstrationHistory, graph.HISTORY.path, history.append,
                                 profile(graph.HISTORY))
    records = task_records(3, seed=SEED)
    good = [demonstration_msg(r["demonstration_id"], r) for r in records]
    graph_client.demo_pub.publish(good[0])
    baseline = graph_client.wait_model(
        lambda m: m.last_demonstration_id == good[0].demonstration_id)
    models = len(graph_client.models)
    watch = {name: StatusWatch(ros_node, name) for name in (LEARNER, EXECUTOR)}
    fuzz = Fuzz(graph_client, good[1], good[0].demonstration_id, np.random.default_rng(SEED))
    assert ros_node.spin_until(fuzz.ready, 60), "a service of the graph is missing"
    used = {name: set() for name in watch}

    def reported(node, subject, words) -> bool:
        for k, s in enumerate(watch[node].seen):
            # (a report's subject is cut short: some of these ids are kilobytes long)
            if k not in used[node] and s.subject == subject[:SUBJECT_CHARS] \
                    and words in s.message:
                used[node].add(k)
                return True
        return False

    wrong = []
    for _ in range(ROUNDS):
        sent = fuzz.send_round(PER_ROUND)
        calls = [s[1:3] for s in sent if s[0] == "call"]
        expected = ([s[1:] for s in sent if s[0] == "status"]
                    + [s[3] for s in sent if s[0] == "call" and s[3] is not None])
        assert ros_node.spin_until(lambda: all(f.done() for f, _ in calls), 60), \
            f"unanswered calls: {[n for f, n in calls if not f.done()]}"
        wrong += [(name, f.result().message[:200]) for f, name in calls
                  if not refused(name, f.result())]
        pending = list(expected)

        def settled() -> bool:
            # The most specific words first: a retraction's "refused: " about id nan would
            # otherwise take the status of an answer's "answer refused: no open question"
            # about the same id when that one arrives first, and leave the answer's unmatched.
            pending[:] = [p for p in sorted(pending, key=lambda p: -len(p[2]))
                          if not reported(*p)]
            return not pending
        ros_node.spin_until(settled, 60)
        newest = [(x.subject[:20], x.message[:90]) for x in watch[LEARNER].seen[-12:]]
        assert not pending, (f"not reported: {[(n, s[:40], w) for n, s, w in pending]}; the "
                             f"learner's newest statuses: {newest}")
    assert not wrong, f"accepted, though malformed: {wrong[:5]}"
    assert fuzz.count >= 500 and len(fuzz.kinds) >= 15, fuzz.kinds

    # Nobody crashed, and the learner's state is what it was.
    assert {name: child.popen.poll() for name, child in nodes.items()} == dict.fromkeys(nodes)
    assert len(graph_client.models) == models, "a malformed input changed the model"
    assert ros_node.spin_until(lambda: history, 30)
    assert [(d.demonstration_id, d.retracted) for d in history[-1].demonstrations] == [
        (good[0].demonstration_id, False)], "a malformed input changed the stored ones"
    graph_client.demo_pub.publish(good[2])
    after = graph_client.wait_model(lambda m: m.last_demonstration_id == good[2].demonstration_id)
    assert after.demonstrations == baseline.demonstrations + 1 == 2
    for name, child in nodes.items():
        assert "Traceback" not in child.output(), (name, child.output()[-3000:])
