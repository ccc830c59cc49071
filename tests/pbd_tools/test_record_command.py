"""pbd record writes a rosbag2 (MCAP) folder that rosbags reads back; pbd bag-info."""
import json
from pathlib import Path
import signal
import struct
import subprocess
import time

import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml

from pbd_tools.message_definition import msg_dependencies, ros2msg_definition

HERE = Path(__file__).parent
PEERS = HERE.parent / "peers"
PUBLISHER = PEERS / "latched_publisher.py"
MSG_SOURCES = HERE.parents[1] / "ros2_ws" / "src" / "pbd_msgs" / "msg"
MODEL_FIELDS = "{revision: 4, strategy: exact, subset: [object.color], scores: [0.25]}"


def source_typestore():
    """Jazzy's standard types plus pbd_msgs parsed by rosbags from the source .msg files."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in MSG_SOURCES.glob("*.msg"):
        types.update(get_types_from_msg(path.read_text(), f"pbd_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def mcap_records(path: Path, opcode: int) -> list[bytes]:
    """
    Read the bodies of the top-level records of an MCAP file with ``opcode``.

    Read here byte by byte after the MCAP specification, not with the library that wrote
    the file: the summary section repeats every channel outside the chunks.
    """
    data = path.read_bytes()
    assert data[:8] == b"\x89MCAP0\r\n", "not an MCAP file"
    at, out = 8, []
    while at + 9 <= len(data) - 8:
        op, length = struct.unpack_from("<BQ", data, at)
        if op == opcode:
            out.append(data[at + 9:at + 9 + length])
        at += 9 + length
    return out


def mcap_string(body: bytes, at: int) -> tuple[str, int]:
    (size,) = struct.unpack_from("<I", body, at)
    return body[at + 4:at + 4 + size].decode(), at + 4 + size


def mcap_map(body: bytes, at: int) -> dict[str, str]:
    (size,) = struct.unpack_from("<I", body, at)
    out, at, end = {}, at + 4, at + 4 + size
    while at < end:
        key, at = mcap_string(body, at)
        out[key], at = mcap_string(body, at)
    return out


def mcap_channels(path: Path) -> dict[str, dict[str, str]]:
    """Map topic -> the metadata of its channel record (id, schema id, topic, encoding, map)."""
    out = {}
    for body in mcap_records(path, 0x04):
        topic, at = mcap_string(body, 4)
        _, at = mcap_string(body, at)
        out[topic] = mcap_map(body, at)
    return out


def mcap_metadata(path: Path) -> dict[str, dict[str, str]]:
    """Map name -> the map of each metadata record (rosbag2 writes one named rosbag2)."""
    out = {}
    for body in mcap_records(path, 0x0C):
        name, at = mcap_string(body, 0)
        out[name] = mcap_map(body, at)
    return out


def installed_type_hash(type_string: str) -> str:
    """Read the RIHS01 hash in the type description rosidl installed for ``type_string``."""
    from ament_index_python.packages import get_package_share_directory
    package, kind, name = type_string.split("/")
    text = (Path(get_package_share_directory(package)) / kind / f"{name}.json").read_text()
    (entry,) = [t for t in json.loads(text)["type_hashes"] if t["type_name"] == type_string]
    return entry["hash_string"]


def metadata(bag: Path) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def topic_metadata(bag: Path) -> dict:
    return {t["topic_metadata"]["name"]: t for t in metadata(bag)["topics_with_message_count"]}


@pytest.fixture
def publishers(spawn):
    model = spawn.python(PUBLISHER, "/pbd/model", "pbd_msgs/msg/TaskModel", MODEL_FIELDS)
    status = spawn.python(PUBLISHER, "/pbd/status", "pbd_msgs/msg/NodeStatus",
                          "{node: learner, level: 2, message: boom}", "--volatile")
    other = spawn.python(PUBLISHER, "/elsewhere/scene", "pbd_msgs/msg/Scene", "{scene_id: s1}")
    for child in (model, status, other):
        child.wait_for_output("ready")


def raw_messages(bag, topic) -> list[bytes]:
    """Read the serialized messages of ``topic`` in ``bag`` with rosbags."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        wanted = [c for c in reader.connections if c.topic == topic]
        return [bytes(raw) for _, _, raw in reader.messages(connections=wanted)]


def test_record_until_sigint_and_read_back(publishers, spawn, pbd_exe, tmp_path):
    bag = tmp_path / "bag"
    rec = spawn([pbd_exe, "record", bag])
    rec.wait_for_output("first message on /pbd/model")
    rec.wait_for_output("first message on /pbd/status")
    rec.send_signal(signal.SIGINT)
    assert rec.wait() == 0, rec.output()
    assert "stopped (SIGINT)" in rec.output()

    info = metadata(bag)
    assert info["storage_identifier"] == "mcap" and info["version"] == 9
    assert info["ros_distro"] == "jazzy"
    assert info["relative_file_paths"] == ["bag.mcap"] and (bag / "bag.mcap").is_file()
    topics = topic_metadata(bag)
    assert set(topics) == {"/pbd/model", "/pbd/status"}  # default: /pbd/ topics only
    model_qos, = topics["/pbd/model"]["topic_metadata"]["offered_qos_profiles"]
    assert model_qos["durability"] == "transient_local" and model_qos["reliability"] == "reliable"
    status_qos, = topics["/pbd/status"]["topic_metadata"]["offered_qos_profiles"]
    assert status_qos["durability"] == "volatile"

    store = source_typestore()
    for name, typ in (("/pbd/model", "pbd_msgs/msg/TaskModel"),
                      ("/pbd/status", "pbd_msgs/msg/NodeStatus")):
        meta = topics[name]["topic_metadata"]
        assert meta["type"] == typ and meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"] == store.hash_rihs01(typ)

    # As Jazzy's rosbag2 writes them: every MCAP channel carries its QoS offers and its
    # type hash, and the rosbag2 metadata record names the distribution.
    channels = mcap_channels(bag / "bag.mcap")
    assert set(channels) == {"/pbd/model", "/pbd/status"}
    for name, typ in (("/pbd/model", "pbd_msgs/msg/TaskModel"),
                      ("/pbd/status", "pbd_msgs/msg/NodeStatus")):
        assert set(channels[name]) == {"offered_qos_profiles", "topic_type_hash"}
        assert channels[name]["topic_type_hash"] == installed_type_hash(typ)
        assert channels[name]["topic_type_hash"].startswith("RIHS01_")
        assert len(channels[name]["topic_type_hash"]) == len("RIHS01_") + 64
        offered, = yaml.safe_load(channels[name]["offered_qos_profiles"])
        assert offered["reliability"] == "reliable"
    serialized = yaml.safe_load(mcap_metadata(bag / "bag.mcap")["rosbag2"]["serialized_metadata"])
    assert serialized["ros_distro"] == "jazzy"

    decoded = {"/pbd/model": [], "/pbd/status": []}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            decoded[connection.topic].append(store.deserialize_cdr(raw, connection.msgtype))
        for connection in reader.connections:
            # The embedded definition is complete: rosbags rebuilds the same type from it.
            embedded = get_typestore(Stores.EMPTY)
            embedded.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
            assert (embedded.hash_rihs01(connection.msgtype)
                    == store.hash_rihs01(connection.msgtype))
    (model,) = decoded["/pbd/model"]
    assert model.revision == 4 and model.strategy == "exact"
    assert list(model.subset) == ["object.color"] and list(model.scores) == [0.25]
    assert decoded["/pbd/status"]
    assert all(s.node == "learner" and s.level == 2 for s in decoded["/pbd/status"])
    assert topics["/pbd/status"]["message_count"] == len(decoded["/pbd/status"])

    check = subprocess.run([pbd_exe, "bag-info", bag, "--check"], capture_output=True,
                           text=True, timeout=60)
    assert check.returncode == 0, check.stderr
    assert "Storage id:        mcap" in check.stdout
    # the size is the serialized bytes of the topic's messages, as the bag holds them
    from pbd_tools.commands.bag_info import _size

    model_bytes = len(raw_messages(bag, "/pbd/model")[0])
    assert ("Topic: /pbd/model | Type: pbd_msgs/msg/TaskModel | Count: 1 | "
            f"Size: {_size(model_bytes)} | "
            "Serialization Format: cdr | QoS: reliable transient_local") in check.stdout
    total = 1 + len(decoded["/pbd/status"])
    assert f"Check:             {total} of {total} messages decoded" in check.stdout


def test_record_named_topics_until_sigterm(publishers, spawn, pbd_exe, tmp_path):
    bag = tmp_path / "named"
    rec = spawn([pbd_exe, "record", bag, "/elsewhere/scene"])
    rec.wait_for_output("first message on /elsewhere/scene")
    rec.send_signal(signal.SIGTERM)
    assert rec.wait() == 0, rec.output()
    assert "stopped (SIGTERM)" in rec.output()
    topics = topic_metadata(bag)
    assert set(topics) == {"/elsewhere/scene"} and topics["/elsewhere/scene"]["message_count"] == 1
    with Reader(bag) as reader:
        (connection, _, raw), = list(reader.messages())
    assert source_typestore().deserialize_cdr(raw, connection.msgtype).scene_id == "s1"


@pytest.mark.dds   # listens on DDS
def test_record_for_a_duration_leaves_a_readable_bag(pbd_exe, tmp_path):
    bag = tmp_path / "empty"
    out = subprocess.run([pbd_exe, "record", bag, "/pbd/nothing_here", "--duration", "1"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "stopped (duration reached)" in out.stderr
    with Reader(bag) as reader:
        assert reader.message_count == 0
    assert metadata(bag)["storage_identifier"] == "mcap"


def test_record_refuses_an_existing_folder(pbd_exe, tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    out = subprocess.run([pbd_exe, "record", tmp_path, "--duration", "1"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "exists already" in out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_dependencies_follow_rosbag2s_rules():
    text = ("# geometry_msgs/Pose in a comment is no field\n"
            "Header header\n"
            "uint8 KIND=1\n"
            "foo_msgs/Bar[] bars  # trailing comment\n"
            "int32[3] fixed\n"
            "string<=5 short\n"
            "foo_msgs/Bar again\n"
            "Attribute[<=4] bounded\n")
    assert msg_dependencies(text, "pkg") == ["foo_msgs/Bar", "pkg/Attribute", "pkg/Header"]


def test_definition_embeds_each_dependency_once():
    text = ros2msg_definition("pbd_msgs/msg/Scene")
    assert text.startswith((MSG_SOURCES / "Scene.msg").read_text())
    blocks = text.split("\n" + "=" * 80 + "\n")
    headers = [b.splitlines()[0] for b in blocks[1:]]
    assert sorted(headers) == sorted(set(headers))
    assert set(headers) == {"MSG: pbd_msgs/SceneObject", "MSG: pbd_msgs/Attribute",
                            "MSG: geometry_msgs/Pose", "MSG: geometry_msgs/Point",
                            "MSG: geometry_msgs/Quaternion", "MSG: std_msgs/Header",
                            "MSG: builtin_interfaces/Time"}


def test_a_restarted_publisher_is_announced_again(spawn, pbd_exe, tmp_path):
    # The first process dies by SIGKILL, without a word to DDS; the second is a new
    # publisher of the same node name, and is announced once more when discovery shows it
    # (benchmarks/chaos.py waits for such announcements before it stops a graph).
    bag = tmp_path / "bag"
    rec = spawn([pbd_exe, "record", bag, "/pbd/status"])
    rec.wait_for_output("writing")
    fields = "{{node: /pbd/learner, level: 0, message: {}}}"
    first = spawn.python(PUBLISHER, "/pbd/status", "pbd_msgs/msg/NodeStatus",
                         fields.format("first"), "--ros-args", "-r", "__node:=learner",
                         "-r", "__ns:=/pbd")
    first.wait_for_output("ready")
    rec.wait_for_output("publisher of /pbd/status: ")
    rec.wait_for_output("first message on /pbd/status")
    first.send_signal(signal.SIGKILL)
    first.wait()
    second = spawn.python(PUBLISHER, "/pbd/status", "pbd_msgs/msg/NodeStatus",
                          fields.format("second"), "--ros-args", "-r", "__node:=learner",
                          "-r", "__ns:=/pbd")
    second.wait_for_output("ready")
    end = time.monotonic() + 60
    # Its name comes with discovery's node information, which may lag behind the
    # endpoint itself (rmw then says _NODE_NAME_UNKNOWN_): the count is what matters.
    while rec.output().count("publisher of /pbd/status: ") < 2:
        assert time.monotonic() < end, rec.output()
        time.sleep(0.05)
    rec.send_signal(signal.SIGINT)
    assert rec.wait() == 0, rec.output()
    store = source_typestore()
    with Reader(bag) as reader:
        messages = [store.deserialize_cdr(raw, c.msgtype).message
                    for c, _, raw in reader.messages()]
    assert messages[0] == "first", (messages, rec.output())


def test_record_with_o_records_action_feedback_and_diagnostics(spawn, pbd_exe, tmp_path,
                                                               ros_node, spin_until):
    # As ros2 bag record: -o names the bag; the default takes the graph's topics, an
    # action's feedback (pbd_msgs/action/ExecuteModel_FeedbackMessage) and /diagnostics.
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from pbd_msgs.action import ExecuteModel

    from pbd_tools import graph
    from pbd_tools.qos import action_feedback_profile

    diagnostics = spawn.python(PUBLISHER, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                               "{status: [{level: 1, name: /pbd/world, message: slow}]}",
                               "--volatile")
    diagnostics.wait_for_output("ready")
    bag = tmp_path / "actions"
    rec = spawn([pbd_exe, "record", "-o", bag])
    rec.wait_for_output("writing")
    feedback = ros_node.create_publisher(ExecuteModel.Impl.FeedbackMessage,
                                         graph.EXECUTE_MODEL.feedback_topic,
                                         action_feedback_profile())
    sent = ExecuteModel.Impl.FeedbackMessage()
    sent.feedback.execution_id, sent.feedback.phase = "exec-1", "carry"

    def recorded() -> bool:
        feedback.publish(sent)
        out = rec.output()
        return all(f"first message on {t}" in out
                   for t in (graph.EXECUTE_MODEL.feedback_topic, "/diagnostics"))
    assert spin_until(recorded, 60), rec.output()
    ros_node.destroy_publisher(feedback)
    rec.send_signal(signal.SIGINT)
    assert rec.wait() == 0, rec.output()
    assert "skipping" not in rec.output(), rec.output()
    topics = topic_metadata(bag)
    assert topics[graph.EXECUTE_MODEL.feedback_topic]["topic_metadata"]["type"] == \
        "pbd_msgs/action/ExecuteModel_FeedbackMessage"
    assert topics["/diagnostics"]["topic_metadata"]["type"] == \
        "diagnostic_msgs/msg/DiagnosticArray"
    check = subprocess.run([pbd_exe, "bag-info", bag, "--check"], capture_output=True,
                           text=True, timeout=60)
    assert check.returncode == 0, check.stdout + check.stderr
    from rclpy.serialization import deserialize_message
    with Reader(bag) as reader:
        got = {c.topic: raw for c, _, raw in reader.messages()}
    msg = deserialize_message(bytes(got[graph.EXECUTE_MODEL.feedback_topic]),
                              ExecuteModel.Impl.FeedbackMessage)
    assert msg.feedback.execution_id == "exec-1" and msg.feedback.phase == "carry"
    status = deserialize_message(bytes(got["/diagnostics"]), DiagnosticArray).status[0]
    assert status.level == DiagnosticStatus.WARN and status.name == "/pbd/world"


def recorded_revisions(bag: Path, topic: str = "/pbd/model") -> list[int]:
    from pbd_msgs.msg import TaskModel
    from rclpy.serialization import deserialize_message
    with Reader(bag) as reader:
        return [deserialize_message(bytes(raw), TaskModel).revision
                for c, _, raw in reader.messages() if c.topic == topic]


RUNS = 20


def test_a_recording_started_first_holds_the_session_or_says_what_it_lacks(
        spawn, pbd_exe, tmp_path):
    # A learner that starts with the rest of the graph gets the latched backlog of
    # demonstrations at once and publishes its models in a burst: on /pbd/model, which
    # keeps only the newest, and on /pbd/model_history, which keeps every revision.
    # Started before the graph, the recorder is subscribed before the publisher exists;
    # when DDS matched it after the burst began, /pbd/model lacks the first revisions and
    # the bag and the console say how many, and /pbd/model_history still holds them all.
    # The SIGINT comes right after the first message: what the burst sent after it is
    # taken in before the bag is closed. 20 recordings in a row, every one whole.
    # One observer serves them all: its demonstration is latched, so each run's fresh learner
    # gets it at once, as from an observer started with it; the recorder records neither it
    # nor its topic, and a recorder and a learner (the two under test) start anew each run.
    observer = spawn.python(PUBLISHER, "/pbd/demonstrations", "pbd_msgs/msg/Demonstration",
                            "{demonstration_id: d1}")
    observer.wait_for_output("ready")
    complete = 0
    for run in range(RUNS):
        bag = tmp_path / f"run{run}"
        rec = spawn([pbd_exe, "record", bag, "/pbd/model", "/pbd/model_history"])
        rec.wait_for_output("writing")
        learner = spawn.python(PEERS / "model_on_demonstration.py", "3")
        learner.wait_for_output("published")
        rec.wait_for_output("first message on /pbd/model", 60)
        rec.send_signal(signal.SIGINT)
        assert rec.wait() == 0, rec.output()
        learner.stop()
        assert recorded_revisions(bag, "/pbd/model_history") == [1, 2, 3], (run, rec.output())
        revisions = recorded_revisions(bag)
        assert revisions == list(range(4 - len(revisions), 4)), (run, rec.output())
        lacking = 3 - len(revisions)
        missed = metadata(bag)["custom_data"] or {}
        assert missed == ({"pbd.missed./pbd/model": str(lacking)} if lacking else {}), \
            (run, rec.output())
        assert (f"missed {lacking} message" in rec.output()) == bool(lacking), rec.output()
        complete += not lacking
    print(f"{complete} of {RUNS} recordings had every revision on /pbd/model too")
    observer.stop()


def test_a_recording_that_missed_messages_says_so(spawn, pbd_exe, tmp_path):
    # The publisher has sent three revisions before the recorder starts: a latched topic
    # of depth 1 keeps the newest, and the gap in its sequence numbers shows two missed.
    learner = spawn.python(PEERS / "model_on_demonstration.py", "3")
    observer = spawn.python(PUBLISHER, "/pbd/demonstrations", "pbd_msgs/msg/Demonstration",
                            "{demonstration_id: d1}")
    learner.wait_for_output("published")
    bag = tmp_path / "late"
    rec = spawn([pbd_exe, "record", bag, "/pbd/model"])
    rec.wait_for_output("first message on /pbd/model")
    rec.wait_for_output("missed 2 messages of /pbd/model")
    rec.send_signal(signal.SIGINT)
    assert rec.wait() == 0, rec.output()
    observer.stop()
    assert recorded_revisions(bag) == [3]
    assert metadata(bag)["custom_data"] == {"pbd.missed./pbd/model": "2"}
    assert "/pbd/model: 1 (2 missed before)" in rec.output()


def test_record_all_takes_every_topic_and_no_topic_list(publishers, spawn, pbd_exe, tmp_path):
    # -a is ros2 bag record -a: every topic, not only the graph's.
    bag = tmp_path / "all"
    rec = spawn([pbd_exe, "record", "-a", "-o", bag])
    for topic in ("/pbd/model", "/pbd/status", "/elsewhere/scene"):
        rec.wait_for_output(f"first message on {topic}")
    rec.send_signal(signal.SIGINT)
    assert rec.wait() == 0, rec.output()
    assert {"/pbd/model", "/pbd/status", "/elsewhere/scene"} <= set(topic_metadata(bag))
    refused = subprocess.run([pbd_exe, "record", "-a", "-o", tmp_path / "no", "/pbd/model"],
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "-a records every topic" in refused.stderr
    assert not (tmp_path / "no").exists()
