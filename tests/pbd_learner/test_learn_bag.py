"""
`pbd learn --bag`: a recorded session relearnt offline, retractions and answers in order.

The bag is written the way the live graph fills it: each demonstration on
/pbd/demonstrations, and after every change the learner's history on /pbd/history (built
here by a real LearningSession, the learner node's core, and its message conversions).
"""
import json
import subprocess

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from pbd_learner.commands.learn import history_changes
from pbd_learner.demonstration_store import DemonstrationStore
from pbd_learner.learning_session import LearningSession
from pbd_learner.nodes.conversions import history_to_msg
from pbd_msgs.msg import Demonstration, Instance
from pbd_sim import matching_task as mt
from pbd_sim.errors import PlacementErrors
from pbd_sim.instructors import RandomInstructor
from pbd_tools import graph
from pbd_tools.bag import Rosbag2Writer, to_rosbags_qos
from pbd_tools.message_definition import ros2msg_definition, type_description_hash

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def records(n, seed=3):
    """``n`` demonstrations of task1, one block of the first two on a wrong place."""
    rule = mt.TASKS["task1"]
    instructor = RandomInstructor(rule, np.random.default_rng(seed))
    errors = PlacementErrors(np.random.default_rng(7), mistakes=1, within=2)
    out = []
    for i in range(n):
        scene = instructor.next_scene()
        out.append(mt.demonstration_record(scene, rule,
                                           errors.apply(scene, mt.demonstrate(scene, rule), i)))
    return out


def demonstration_msg(r) -> Demonstration:
    return Demonstration(
        demonstration_id=r["demonstration_id"], scene_id=r["scene_id"], instructor="test",
        feature_names=list(r["features"]),
        instances=[Instance(block_id=b, place_id=p, values=[str(v) for v in row], label=y)
                   for row, y, b, p in zip(r["instances"], r["labels"], r["blocks"],
                                           r["places"])])


class LiveSession:
    """A live session whose inputs and history snapshots are written to a bag."""

    def __init__(self, path, strategy):
        self.session = LearningSession(DemonstrationStore(":memory:"), strategy)
        self.writer = Rosbag2Writer(path)
        self.writer.open()
        self.stamp = 1_700_000_000 * 10**9
        self.topics = {}
        for topic in (graph.DEMONSTRATIONS, graph.HISTORY):
            self.topics[topic.path] = self.writer.add_connection(
                topic.path, topic.type, msgdef=ros2msg_definition(topic.type),
                rihs01=type_description_hash(topic.type),
                offered_qos_profiles=[to_rosbags_qos(LATCHED)])
        self.updates = []

    def write(self, topic, msg):
        self.stamp += 10**8
        self.writer.write(self.topics[topic], self.stamp, serialize_message(msg))

    def changed(self, update):
        self.updates.append(update)
        self.write(graph.HISTORY.path, history_to_msg(self.session.history()))

    def demonstrate(self, r):
        self.write(graph.DEMONSTRATIONS.path, demonstration_msg(r))
        self.changed(self.session.add_demonstration(
            r["demonstration_id"], r["features"], r["instances"], r["labels"],
            blocks=r["blocks"], places=r["places"], instructor="test", scene_id=r["scene_id"]))

    def close(self):
        self.writer.close()


def relearn(pbd_exe, bag, strategy):
    out = subprocess.run([pbd_exe, "learn", "--bag", bag, "--strategy", strategy],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return [json.loads(line) for line in out.stdout.splitlines()]


def test_retractions_and_answers_are_relearnt_in_order(tmp_path, pbd_exe):
    demos = records(5)
    live = LiveSession(tmp_path / "bag", "robust")
    for r in demos[:4]:
        live.demonstrate(r)
    # a demonstration delivered twice (a latched history re-sent) counts once
    live.write(graph.DEMONSTRATIONS.path, demonstration_msg(demos[0]))
    q = live.session.question
    assert q is not None and q.kind == "placement", "the robot should suspect the mistake"
    live.changed(live.session.answer(q.question_id, "mistake")[0])
    second = demos[1]["demonstration_id"]
    live.session.retract(second)
    live.changed(live.session.update)
    block = demos[2]["blocks"][0]
    live.session.retract(demos[2]["demonstration_id"], block)
    live.changed(live.session.update)
    live.session.retract(second, restore=True)
    live.changed(live.session.update)
    live.demonstrate(demos[4])
    live.close()

    lines = relearn(pbd_exe, tmp_path / "bag", "robust")
    assert [(d["event"], d["id"]) for d in lines] == [
        *[("demonstration", r["demonstration_id"]) for r in demos[:4]],
        ("answer", f"{q.demonstration_id}/{q.block_id}"),
        ("retraction", second),
        ("retraction", f"{demos[2]['demonstration_id']}/{block}"),
        ("restoration", second),
        ("demonstration", demos[4]["demonstration_id"])]
    assert [d["subset"] for d in lines] == [list(u.subset) for u in live.updates]
    assert [d["suspects"] for d in lines] == [[s.to_dict() for s in u.suspects]
                                              for u in live.updates]
    assert [d["train_accuracy"] for d in lines] == [u.train_accuracy for u in live.updates]

    # Another strategy learns the same inputs its own way, without failing on them.
    other = relearn(pbd_exe, tmp_path / "bag", "paper")
    assert [d["event"] for d in other][:4] == ["demonstration"] * 4
    assert other[-1]["id"] == demos[4]["demonstration_id"]


def test_history_changes_of_whole_and_partial_retractions():
    from pbd_msgs.msg import DemonstrationHistory, DemonstrationRecord, PlacementRecord

    def history(whole, b0, answer=""):
        return DemonstrationHistory(demonstrations=[DemonstrationRecord(
            demonstration_id="d1", retracted=whole,
            placements=[PlacementRecord(block_id="b0", retracted=b0, answer=answer),
                        PlacementRecord(block_id="b1", retracted=whole)])])

    snapshots = [history(False, False), history(False, True), history(True, True),
                 history(False, True), history(False, True, "intended")]
    changes = [list(history_changes(a, b)) for a, b in zip(snapshots, snapshots[1:])]
    assert changes == [[("retract", "d1", "b0")], [("retract", "d1", "")],
                       [("restore", "d1", "")], [("answer", "d1", "b0", "intended")]]
    assert list(history_changes(None, snapshots[0])) == []   # a new demonstration


def test_a_missing_bag_or_one_without_demonstrations_exits_2(tmp_path, pbd_exe):
    out = subprocess.run([pbd_exe, "learn", "--bag", tmp_path / "nowhere"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "no bag" in out.stderr, out.stderr
    empty = LiveSession(tmp_path / "empty", "paper")
    empty.close()
    out = subprocess.run([pbd_exe, "learn", "--bag", tmp_path / "empty"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "no demonstrations" in out.stderr, out.stderr
    out = subprocess.run([pbd_exe, "learn"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "give either DEMOS.jsonl or --bag BAG" in out.stderr


def test_a_bag_is_relearnt_with_the_strategy_its_models_name(tmp_path, pbd_exe):
    from pbd_msgs.msg import TaskModel

    live = LiveSession(tmp_path / "bag", "exact")
    model = live.writer.add_connection(
        graph.MODEL.path, graph.MODEL.type, msgdef=ros2msg_definition(graph.MODEL.type),
        rihs01=type_description_hash(graph.MODEL.type),
        offered_qos_profiles=[to_rosbags_qos(LATCHED)])
    for revision, r in enumerate(records(3), start=1):
        live.demonstrate(r)
        live.stamp += 10**8
        live.writer.write(model, live.stamp, serialize_message(
            TaskModel(revision=revision, strategy="exact",
                      subset=list(live.updates[-1].subset))))
    live.close()

    chosen = subprocess.run([pbd_exe, "learn", "--bag", tmp_path / "bag"],
                            capture_output=True, text=True, timeout=300)
    assert chosen.returncode == 0, chosen.stderr
    assert "pbd learn: strategy exact (the strategy of the bag's models)" in chosen.stderr
    lines = [json.loads(line) for line in chosen.stdout.splitlines()]
    assert lines == relearn(pbd_exe, tmp_path / "bag", "exact")
    assert [d["subset"] for d in lines] == [list(u.subset) for u in live.updates]
    # --strategy still decides, and nothing claims otherwise
    named = subprocess.run([pbd_exe, "learn", "--bag", tmp_path / "bag", "--strategy", "paper"],
                           capture_output=True, text=True, timeout=300)
    assert named.returncode == 0 and "strategy exact" not in named.stderr, named.stderr


def test_reading_scores_of_a_bag_are_read_and_bad_ones_left_out(tmp_path, pbd_exe):
    """Demonstration.scores: said on the demonstration's line; a bad entry warned and dropped."""
    from pbd_msgs.msg import ReadingScores

    demos = records(3)
    live = LiveSession(tmp_path / "bag", "paper")
    scored = [demonstration_msg(r) for r in demos]
    scored[0].scores = [ReadingScores(object_id="b0", attributes=["size", "outside_shape"],
                                      scores=[0.9, 0.6]),
                        ReadingScores(object_id="p1", attributes=["size"], scores=[0.99])]
    scored[1].scores = [ReadingScores(object_id="nobody", attributes=["size"], scores=[0.9])]
    for r, msg in zip(demos, scored):
        live.write(graph.DEMONSTRATIONS.path, msg)
        live.changed(live.session.add_demonstration(
            r["demonstration_id"], r["features"], r["instances"], r["labels"],
            blocks=r["blocks"], places=r["places"], instructor="test", scene_id=r["scene_id"]))
    live.close()
    out = subprocess.run([pbd_exe, "learn", "--bag", tmp_path / "bag", "--strategy", "paper"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    assert [d["subset"] for d in lines] == [list(u.subset) for u in live.updates]
    assert lines[0]["reading_scores"] == {"objects": 2, "least": pytest.approx(0.6),
                                          "least_sure": "b0.outside_shape"}
    assert "reading_scores" not in lines[1] and "reading_scores" not in lines[2]
    assert (f"the reading scores of {demos[1]['demonstration_id']} left out: 'scores' names "
            "'nobody'") in out.stderr
