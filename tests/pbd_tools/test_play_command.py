"""pbd play: a bag republished with its recorded QoS, at a scaled pace, looped, stopped."""
import signal
import subprocess
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from pbd_msgs.msg import NodeStatus, TaskModel
from pbd_tools.bag import Rosbag2Writer, to_rosbags_qos
from pbd_tools.message_definition import ros2msg_definition, type_description_hash

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
VOLATILE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
T0 = 1_700_000_000 * 10**9


def write_bag(path, topics, type_hash=None):
    """
    Write a bag of ``topics``: (topic, message class, offered QoS, [(seconds, message)]).

    ``type_hash``, if given, is recorded for every topic instead of the installed one.
    """
    with Rosbag2Writer(path) as writer:
        for topic, cls, qos, messages in topics:
            type_string = f"pbd_msgs/msg/{cls.__name__}"
            connection = writer.add_connection(
                topic, type_string, msgdef=ros2msg_definition(type_string),
                rihs01=type_hash or type_description_hash(type_string),
                offered_qos_profiles=[to_rosbags_qos(qos)])
            for seconds, msg in messages:
                writer.write(connection, T0 + int(seconds * 1e9), serialize_message(msg))
    return path


@pytest.fixture
def bag(tmp_path):
    return write_bag(tmp_path / "session", [
        ("/pbd/model", TaskModel, LATCHED, [(0.0, TaskModel(revision=3, subset=["a"]))]),
        ("/pbd/status", NodeStatus, VOLATILE,
         [(0.1 * k, NodeStatus(node="learner", message=f"s{k}")) for k in range(3)]),
    ])


def test_play_republishes_latched_topics_latched_and_stops_on_ctrl_c(
        bag, spawn, pbd_exe, ros_node, spin_until):
    play = spawn([pbd_exe, "play", bag, "--loop"])
    play.wait_for_output("playing /pbd/status")
    assert spin_until(lambda: len(ros_node.get_publishers_info_by_topic("/pbd/model")) == 1
                      and ros_node.get_publishers_info_by_topic("/pbd/status"), 30)
    (model_pub,) = ros_node.get_publishers_info_by_topic("/pbd/model")
    (status_pub,) = ros_node.get_publishers_info_by_topic("/pbd/status")
    assert model_pub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert model_pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    assert status_pub.qos_profile.durability == DurabilityPolicy.VOLATILE
    # A subscription made now still receives the latched model; the looped volatile
    # status keeps coming, more often than the bag holds it.
    models, statuses = [], []
    subs = [ros_node.create_subscription(TaskModel, "/pbd/model", models.append, LATCHED),
            ros_node.create_subscription(NodeStatus, "/pbd/status", statuses.append, VOLATILE)]
    assert spin_until(lambda: models and len(statuses) > 3, 60), (models, statuses)
    for s in subs:   # the module's other tests count the subscribers of these topics
        ros_node.destroy_subscription(s)
    assert models[0].revision == 3 and list(models[0].subset) == ["a"]
    assert {s.message for s in statuses} == {"s0", "s1", "s2"}
    play.send_signal(signal.SIGINT)
    assert play.wait(30) == 0, play.output()
    assert "stopped (SIGINT)" in play.output() and "Traceback" not in play.output()


def test_wait_for_subscribers_delivers_even_volatile_topics_whole(
        bag, spawn, pbd_exe, ros_node, spin_until):
    play = spawn([pbd_exe, "play", bag, "--topics", "/pbd/status",
                  "--wait-for-subscribers", "120"])
    play.wait_for_output("playing /pbd/status")
    statuses = []
    assert play.popen.poll() is None            # waiting: nobody subscribes yet
    sub = ros_node.create_subscription(NodeStatus, "/pbd/status", statuses.append, VOLATILE)
    # Volatile: only a subscription matched before publishing receives anything.
    assert play.wait(180) == 0, play.output()
    assert spin_until(lambda: len(statuses) == 3, 30), statuses
    ros_node.destroy_subscription(sub)
    assert [s.message for s in statuses] == ["s0", "s1", "s2"]
    assert "no subscriber" not in play.output()


def played_in(pbd_exe, bag, *flags) -> tuple[float, subprocess.CompletedProcess]:
    start = time.monotonic()
    out = subprocess.run([pbd_exe, "play", bag, *flags], capture_output=True, text=True,
                         timeout=300)
    return time.monotonic() - start, out


@pytest.mark.dds   # plays over DDS
def test_rate_scales_the_recorded_pace(tmp_path, pbd_exe):
    # three messages over 60 s of recording
    bag = write_bag(tmp_path / "slow", [
        ("/pbd/status", NodeStatus, VOLATILE,
         [(s, NodeStatus(message=str(s))) for s in (0.0, 30.0, 60.0)])])
    took, out = played_in(pbd_exe, bag, "--rate", "30")
    assert out.returncode == 0, out.stderr
    assert "stopped (end of the bag): 3 messages on 1 topics" in out.stderr
    assert "/pbd/status: 3" in out.stderr
    # 60 s at rate 30 is 2 s of playback: never less, and far less than the recording.
    assert 2.0 <= took < 60.0, took


@pytest.mark.dds   # plays over DDS
def test_topics_selects_what_is_played(bag, pbd_exe):
    _, out = played_in(pbd_exe, bag, "--topics", "/pbd/status", "--rate", "10",
                       "--wait-for-subscribers", "0.5")
    assert out.returncode == 0, out.stderr
    assert "no subscriber of /pbd/status within 0.5 s; playing anyway" in out.stderr
    assert "playing /pbd/status" in out.stderr and "/pbd/model" not in out.stderr
    assert "3 messages on 1 topics" in out.stderr


@pytest.mark.parametrize("args, message", [
    (["--topics", "/pbd/nothing"], "the bag has no topic /pbd/nothing (it has: /pbd/model, "
                                   "/pbd/status)"),
    (["--rate", "0"], "--rate must be more than 0"),
])
def test_bad_arguments_are_usage_errors(bag, pbd_exe, args, message):
    _, out = played_in(pbd_exe, bag, *args)
    assert out.returncode == 2, out.stderr
    assert "usage: pbd play" in out.stderr and message in out.stderr
    assert "Traceback" not in out.stderr


def test_a_missing_or_broken_bag_is_a_usage_error(tmp_path, pbd_exe):
    _, out = played_in(pbd_exe, tmp_path / "nowhere")
    assert out.returncode == 2 and "no bag" in out.stderr, out.stderr
    (tmp_path / "not_a_bag").mkdir()
    _, out = played_in(pbd_exe, tmp_path / "not_a_bag")
    assert out.returncode == 2 and "no metadata.yaml" in out.stderr, out.stderr
    assert "Traceback" not in out.stderr


def test_a_topic_recorded_with_another_type_definition_is_not_played(tmp_path, pbd_exe):
    other = "RIHS01_" + "0" * 64
    bag = write_bag(tmp_path / "old", [
        ("/pbd/status", NodeStatus, VOLATILE, [(0.0, NodeStatus(message="old"))])], other)
    _, out = played_in(pbd_exe, bag)
    assert out.returncode == 0, out.stderr
    assert "skipping /pbd/status: pbd_msgs/msg/NodeStatus was recorded with another " \
           f"definition (type hash {other}" in out.stderr
    assert "0 messages on 0 topics" in out.stderr
    _, out = played_in(pbd_exe, bag, "--topics", "/pbd/status")
    assert out.returncode == 2 and "cannot play /pbd/status" in out.stderr, out.stderr


def test_wait_for_subscribers_waits_only_for_topics_someone_subscribes_to(
        bag, spawn, pbd_exe, ros_node, spin_until):
    # The whole bag is played, but only /pbd/status has a subscriber in this graph:
    # the wait ends when it is matched, not after --wait-for-subscribers for /pbd/model.
    play = spawn([pbd_exe, "play", bag, "--wait-for-subscribers", "180"])
    play.wait_for_output("playing /pbd/status")
    statuses = []
    sub = ros_node.create_subscription(NodeStatus, "/pbd/status", statuses.append, VOLATILE)
    assert play.wait(120) == 0, play.output()
    assert spin_until(lambda: len(statuses) == 3, 30), statuses
    ros_node.destroy_subscription(sub)
    assert "no subscriber" not in play.output(), play.output()
    assert "stopped (end of the bag): 4 messages on 2 topics" in play.output()
