"""
Record a teaching run of the real graph, play it back, relearn it.

The whole graph (headless pybullet world, observer, learner, proposer, executor and the
scripted instructor) teaches task1 through the launch file while ``pbd record`` records
every /pbd/ topic. The bag is then played with ``pbd play`` into a fresh learner process:

- with the live run's strategy, the fresh learner publishes the same models, revision by
  revision, as the live learner did (read back from the bag);
- with another strategy, it publishes the models ``pbd learn --bag --strategy`` gives
  offline from the same bag.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path
import signal
import subprocess
import sys

from conftest import node_command

LIVE, OTHER = "paper", "jmi"


def chaos_module():
    """Return benchmarks/chaos.py as the module ``chaos`` (loaded once per process)."""
    if "chaos" not in sys.modules:
        path = Path(__file__).resolve().parents[2] / "benchmarks" / "chaos.py"
        spec = importlib.util.spec_from_file_location("chaos", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules["chaos"] = module   # its dataclasses look their module up there
        spec.loader.exec_module(module)
    return sys.modules["chaos"]


def recorded_models(bag) -> list:
    """Read the TaskModel messages of the bag's /pbd/model_history, in the order recorded."""
    from pbd_msgs.msg import TaskModel
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader

    from pbd_tools import graph

    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic == graph.MODELS.path]
        return [deserialize_message(bytes(raw), TaskModel)
                for _, _, raw in reader.messages(connections=wanted)]


def summary(models) -> list[tuple]:
    """List (demonstrations, subset, last demonstration) of each model: what must agree."""
    return [(m.demonstrations, list(m.subset), m.last_demonstration_id) for m in models]


def play_into_fresh_learner(strategy, bag, spawn, pbd_exe, ros_node, tmp_path, expected):
    """
    Play the bag's schema and demonstrations into a fresh learner with ``strategy``.

    Returns the ``expected`` number of models it publishes.
    """
    from pbd_msgs.msg import TaskModel

    from pbd_tools import graph
    from pbd_tools.qos import profile

    models = []
    sub = ros_node.create_subscription(TaskModel, graph.MODEL.path, models.append,
                                       profile(graph.MODEL, 100))
    learner = spawn(node_command("pbd_learner", "learner", strategy=strategy,
                                 database=tmp_path / f"{strategy}.sqlite3", fresh_start=True))
    learner.wait_for_output("stored demonstrations")
    # Every model must reach this subscription, not only the latched newest one.
    assert ros_node.spin_until(lambda: sub.get_publisher_count() == 1, 60), learner.output()
    # The observer's declared schema too: the learner checks demonstrations against it.
    play = subprocess.run([pbd_exe, "play", bag, "--topics", graph.SCHEMA.path,
                           graph.DEMONSTRATIONS.path,
                           "--rate", "10", "--wait-for-subscribers", "60"],
                          capture_output=True, text=True, timeout=300)
    assert play.returncode == 0, play.stderr
    assert ros_node.spin_until(lambda: len(models) >= expected, 120), \
        (summary(models), learner.output())
    assert learner.stop() == 0, learner.output()
    ros_node.destroy_subscription(sub)
    assert all(m.strategy == strategy for m in models)
    return models


def declare_topics_to_the_recorder(rec, ros_node) -> list:
    """
    Have ``rec`` subscribe to the topics the test compares before the graph starts.

    A silent publisher of each topic, with the graph's QoS, makes the recorder add the
    topic to the bag at once; returns them (destroy them before anything counts
    publishers).
    """
    from pbd_msgs.msg import Demonstration, FeatureSchema, TaskModel

    from pbd_tools import graph
    from pbd_tools.qos import profile

    topics = ((TaskModel, graph.MODELS), (Demonstration, graph.DEMONSTRATIONS),
              (FeatureSchema, graph.SCHEMA))
    declared = [ros_node.create_publisher(msg_type, topic.path, profile(topic))
                for msg_type, topic in topics]
    for _, topic in topics:
        rec.wait_for_output(f"recording {topic.path} [", 60)
    return declared


# The bag must hold the whole session (issue 27, "A bag that misses the start of a
# session"): a recorder started first can still be discovered by DDS late (once, only as
# the run ended). The learner keeps every revision on /pbd/model_history, latched deep, so
# a late match still receives all of them; the graph runs in a launch of its own (as
# benchmarks/chaos.py does) and stays up until the recorder has heard the learner.
def test_record_play_and_relearn_a_teaching_run(spawn, pbd_exe, ros_node, tmp_path):
    from pbd_tools import graph

    bag = tmp_path / "session"
    rec = spawn([pbd_exe, "record", bag])
    rec.wait_for_output("writing")
    declared = declare_topics_to_the_recorder(rec, ros_node)
    graph_file, teacher_file = chaos_module().split_launch_file(tmp_path)
    args = [f"strategy:={LIVE}", "max_demonstrations:=4", "seed:=3", "log_level:=warn",
            f"database:={tmp_path / 'live.sqlite3'}", f"session:=replay-{tmp_path.name}"]
    nodes = spawn([pbd_exe, "launch", graph_file, *args])
    teach = spawn([pbd_exe, "launch", teacher_file, *args])
    teach.wait(600)
    assert "[instructor] demonstration " in teach.output(), teach.output()
    # The silent publishers send nothing: a first message is the learner's, and the rest
    # of its latched history comes with it (the recorder takes it in before it stops).
    rec.wait_for_output(f"first message on {graph.MODELS.path}", 120)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(60) == 0, rec.output()
    nodes.stop()
    for publisher in declared:
        ros_node.destroy_publisher(publisher)

    live = recorded_models(bag)
    assert live, rec.output()
    assert [m.revision for m in live] == list(range(1, len(live) + 1)), summary(live)
    assert all(m.strategy == LIVE for m in live)
    assert live[-1].demonstrations >= 1

    # Same strategy: the same models as the live learner, revision by revision.
    same = play_into_fresh_learner(LIVE, bag, spawn, pbd_exe, ros_node, tmp_path, len(live))
    assert summary(same) == summary(live)

    # Offline, the same bag gives the live models with the live strategy...
    offline = subprocess.run([pbd_exe, "learn", "--bag", bag, "--strategy", LIVE],
                             capture_output=True, text=True, timeout=300)
    assert offline.returncode == 0, offline.stderr
    lines = [json.loads(line) for line in offline.stdout.splitlines()]
    assert [(d["demonstration"], d["subset"], d["id"]) for d in lines] == summary(live)
    assert all(d["event"] == "demonstration" for d in lines)

    # ...and another strategy's models, which a fresh learner with it publishes too.
    offline = subprocess.run([pbd_exe, "learn", "--bag", bag, "--strategy", OTHER],
                             capture_output=True, text=True, timeout=300)
    assert offline.returncode == 0, offline.stderr
    lines = [json.loads(line) for line in offline.stdout.splitlines()]
    other = play_into_fresh_learner(OTHER, bag, spawn, pbd_exe, ros_node, tmp_path,
                                    len(lines))
    assert summary(other) == [(d["demonstration"], d["subset"], d["id"]) for d in lines]
