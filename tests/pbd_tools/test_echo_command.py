"""pbd echo / topics / nodes against real publisher processes."""
from pathlib import Path
import signal
import subprocess

import pytest
import yaml

from pbd_msgs.msg import TaskModel

HERE = Path(__file__).parent
PEERS = HERE.parent / "peers"
PUBLISHER = PEERS / "latched_publisher.py"
MODEL_FIELDS = "{revision: 4, strategy: paper, subset: [object.color, place.color], " \
               "scores: [0.5, 0.25], train_accuracy: 1.0, demonstrations: 2}"


def run(cmd, timeout=60):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def run_together(*cmds, timeout=60):
    """Run commands at once (each waits for discovery on its own), in order of cmds."""
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for c in cmds]
    results = []
    for proc in procs:
        out, err = proc.communicate(timeout=timeout)
        results.append(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
    return results


def documents(stdout: str) -> list:
    """Parse the YAML documents of echo's output, which ends every message with '---'."""
    assert stdout.endswith("---\n"), stdout
    return [yaml.safe_load(part) for part in stdout.split("---\n")[:-1]]


@pytest.fixture(scope="module")
def model_publisher(module_spawn):
    """Publish a latched TaskModel once on /pbd/model by node /pbd/fake_learner."""
    pub = module_spawn.python(PUBLISHER, "/pbd/model", "pbd_msgs/msg/TaskModel", MODEL_FIELDS,
                              "--ros-args", "-r", "__node:=fake_learner", "-r", "__ns:=/pbd")
    pub.wait_for_output("ready")
    return pub


def test_echo_once_prints_a_latched_message_published_before_it_started(model_publisher,
                                                                        pbd_exe):
    out = run([pbd_exe, "echo", "/pbd/model", "--once", "--timeout", "30"])
    assert out.returncode == 0, out.stderr
    (doc,) = documents(out.stdout)
    assert list(doc) == list(TaskModel.get_fields_and_field_types())
    assert doc["revision"] == 4 and doc["strategy"] == "paper"
    assert doc["subset"] == ["object.color", "place.color"] and doc["scores"] == [0.5, 0.25]
    assert doc["train_accuracy"] == 1.0 and doc["demonstrations"] == 2
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}


def test_a_volatile_echo_misses_the_latched_message(model_publisher, pbd_exe):
    # The publisher published once, before this subscription existed: only a
    # transient_local subscription can receive it (which is what auto QoS chooses).
    out = run([pbd_exe, "echo", "/pbd/model", "--once", "--qos-durability", "volatile",
               "--timeout", "2"])
    assert out.returncode == 1 and out.stdout == "", (out.stdout, out.stderr)
    assert "no message on /pbd/model" in out.stderr


def test_echo_count_from_a_volatile_periodic_publisher(spawn, pbd_exe):
    pub = spawn.python(PUBLISHER, "/pbd/status", "pbd_msgs/msg/NodeStatus",
                       "{node: learner, level: 1, message: still thinking}", "--volatile")
    pub.wait_for_output("ready")
    out = run([pbd_exe, "echo", "/pbd/status", "--count", "3", "--timeout", "30"])
    assert out.returncode == 0, out.stderr
    docs = documents(out.stdout)
    assert len(docs) == 3
    assert all(d["node"] == "learner" and d["level"] == 1 for d in docs)
    # Without a limit it runs until Ctrl-C, and then exits cleanly.
    echo = spawn([pbd_exe, "echo", "/pbd/status"])
    echo.wait_for_output("---\n")
    echo.send_signal(signal.SIGINT)
    assert echo.wait() == 0, echo.output()
    assert "Traceback" not in echo.output()


@pytest.mark.dds   # listens on DDS
def test_echo_without_publisher_reports_it(pbd_exe):
    out = run([pbd_exe, "echo", "/pbd/nobody_publishes_this", "--wait", "1"])
    assert out.returncode == 2
    assert "no publisher of /pbd/nobody_publishes_this" in out.stderr


def test_topics_and_nodes_list_the_graph(model_publisher, spawn, pbd_exe):
    hidden = spawn.python(PUBLISHER, "/pbd/scene", "pbd_msgs/msg/Scene", "{}",
                          "--ros-args", "-r", "__node:=_hidden_world")
    hidden.wait_for_output("ready")
    # A generous bound (the default is 3.5 s) so that a loaded machine cannot fail this.
    wait = ["--spin-time", "6"]
    topics, nodes, every = run_together([pbd_exe, "topics", "-t", *wait],
                                        [pbd_exe, "nodes", *wait],
                                        [pbd_exe, "nodes", "--all", *wait])
    assert topics.returncode == nodes.returncode == every.returncode == 0, topics.stderr
    lines = topics.stdout.splitlines()
    assert "/pbd/model [pbd_msgs/msg/TaskModel]" in lines
    assert "/pbd/scene [pbd_msgs/msg/Scene]" in lines
    names = nodes.stdout.splitlines()
    assert "/pbd/fake_learner" in names and "/_hidden_world" not in names
    assert not any("_pbd_" in n for n in names)  # the tools' own hidden nodes
    every = every.stdout.splitlines()
    assert "/_hidden_world" in every and "/pbd/fake_learner" in every


# A model with a sequence, a string sequence and a string longer than ros2 topic echo's
# default truncate length (128), published on a topic of its own.
LONG = 130
LONG_MODEL = ("{revision: 7, strategy: " + "s" * 200 + ", "
              "scores: [" + ", ".join(str(k) for k in range(LONG)) + "], "
              "subset: [" + ", ".join(f"f{k}" for k in range(LONG)) + "]}")


@pytest.fixture(scope="module")
def long_model_publisher(module_spawn):
    pub = module_spawn.python(PUBLISHER, "/pbd/long_model", "pbd_msgs/msg/TaskModel",
                              LONG_MODEL)
    pub.wait_for_output("ready")
    return pub


def echo_long(pbd_exe, *flags) -> dict:
    out = run([pbd_exe, "echo", "/pbd/long_model", "--once", "--timeout", "30", *flags])
    assert out.returncode == 0, out.stderr
    (doc,) = documents(out.stdout)
    return doc


def test_echo_truncates_arrays_and_strings_by_default(long_model_publisher, pbd_exe):
    doc = echo_long(pbd_exe)
    assert doc["scores"] == [float(k) for k in range(128)] + ["..."]
    assert doc["subset"] == [f"f{k}" for k in range(128)] + ["..."]
    assert doc["strategy"] == "s" * 128 + "..."
    assert doc["revision"] == 7 and doc["tree"] == []   # short ones whole
    # --truncate-length sets the length, as in ros2 topic echo
    doc = echo_long(pbd_exe, "--truncate-length", "3")
    assert doc["scores"] == [0.0, 1.0, 2.0, "..."] and doc["strategy"] == "sss..."


def test_echo_full_length_prints_everything(long_model_publisher, pbd_exe):
    doc = echo_long(pbd_exe, "--full-length")
    assert doc["scores"] == [float(k) for k in range(LONG)]
    assert doc["subset"] == [f"f{k}" for k in range(LONG)]
    assert doc["strategy"] == "s" * 200


def test_echo_no_arr_prints_array_fields_as_type_and_length(long_model_publisher, pbd_exe):
    doc = echo_long(pbd_exe, "--no-arr")
    assert doc["scores"] == f"<sequence type: double, length: {LONG}>"
    assert doc["subset"] == f"<sequence type: string, length: {LONG}>"
    assert doc["tree"] == "<sequence type: pbd_msgs/msg/DecisionNode, length: 0>"
    assert doc["strategy"] == "s" * 128 + "..."          # strings stay (truncated)


def test_echo_no_str_prints_string_fields_as_their_length(long_model_publisher, pbd_exe):
    doc = echo_long(pbd_exe, "--no-str")
    assert doc["strategy"] == "<string length: <200>>"
    assert doc["header"]["frame_id"] == "<string length: <0>>"
    assert doc["subset"][:2] == ["<string length: <2>>", "<string length: <2>>"]
    assert doc["scores"][:2] == [0.0, 1.0]               # numbers stay


def test_echo_takes_the_type_after_the_topic_and_one_field(model_publisher, pbd_exe):
    # As ros2 topic echo takes them: `echo TOPIC TYPE`, `--field a.b`.
    out = run([pbd_exe, "echo", "/pbd/model", "pbd_msgs/msg/TaskModel", "--once",
               "--timeout", "30", "--field", "subset"])
    assert out.returncode == 0, out.stderr
    assert out.stdout == "- object.color\n- place.color\n---\n"
    out = run([pbd_exe, "echo", "/pbd/model", "--once", "--timeout", "30",
               "--field", "header.stamp"])
    assert out.returncode == 0, out.stderr
    assert documents(out.stdout) == [{"sec": 0, "nanosec": 0}]
    out = run([pbd_exe, "echo", "/pbd/model", "--once", "--field", "revision"])
    assert out.returncode == 0 and out.stdout == "4\n---\n", out.stderr


@pytest.mark.parametrize("args, message", [
    (["--field", "header.nope"], "--field header.nope: header has no field 'nope' "
                                 "(fields: stamp, frame_id)"),
    (["--field", "revision.x"], "revision has no field 'x' (not a message)"),
    (["pbd_msgs/msg/TaskModel", "--type", "pbd_msgs/msg/Scene"], "two types given"),
])
def test_echo_refuses_a_field_the_type_does_not_have(model_publisher, pbd_exe, args, message):
    out = run([pbd_exe, "echo", "/pbd/model", *args, "--once", "--timeout", "30"])
    assert out.returncode == 2 and message in out.stderr, out.stderr
    assert "usage: pbd echo" in out.stderr and "Traceback" not in out.stderr


def test_echo_prints_a_byte_field_as_ros2_does(spawn, pbd_exe):
    # /diagnostics levels are `byte`: rosidl_runtime_py prints a byte as the character
    # of its code (level: "\x02"), not PyYAML's !!binary.
    pub = spawn.python(PUBLISHER, "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                       "{status: [{level: 2, name: /pbd/learner, message: boom}]}")
    pub.wait_for_output("ready")
    out = run([pbd_exe, "echo", "/diagnostics", "--once", "--timeout", "30"])
    assert out.returncode == 0, out.stderr
    assert '- level: "\\x02"\n  name: /pbd/learner\n' in out.stdout, out.stdout
    assert "binary" not in out.stdout
    (doc,) = documents(out.stdout)
    assert doc["status"][0]["level"] == "\x02"
    out = run([pbd_exe, "echo", "/diagnostics", "--once", "--field", "status"])
    assert out.returncode == 0 and out.stdout.startswith('- level: "\\x02"\n'), out.stdout
