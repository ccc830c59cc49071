"""The learner node as a real process: bad input and parameters never break it."""
from __future__ import annotations

import pytest

from conftest import demonstration_msg, node_command, task_records


@pytest.fixture(scope="module")
def records():
    return task_records(5)


@pytest.fixture(scope="module")
def learner(module_spawn, tmp_path_factory):
    db = tmp_path_factory.mktemp("learner") / "demos.sqlite3"
    child = module_spawn(node_command("pbd_learner", "learner", database=db, fresh_start=True))
    child.wait_for_output("stored demonstrations")
    return child


def test_bad_demonstrations_are_reported_and_change_nothing(learner, graph_client, records):
    from pbd_msgs.msg import Demonstration, NodeStatus

    good = demonstration_msg("good-1", records[0])
    graph_client.demo_pub.publish(good)
    first = graph_client.wait_model(lambda m: m.last_demonstration_id == "good-1")

    short = demonstration_msg("bad-short", records[1])
    short.instances[3].values = short.instances[3].values[:-2]     # 28 values, not 30
    graph_client.demo_pub.publish(short)
    status = graph_client.wait_status(lambda s: s.subject == "bad-short")
    assert status.level == NodeStatus.WARN
    assert "instance 3 has 28 values, expected 30" in status.message

    empty = Demonstration(demonstration_id="bad-empty", feature_names=list(records[1]["features"]))
    graph_client.demo_pub.publish(empty)
    status = graph_client.wait_status(lambda s: s.subject == "bad-empty")
    assert status.level == NodeStatus.WARN and "at least one instance" in status.message

    labels = demonstration_msg("bad-label", records[1])
    labels.instances[0].label = 7
    graph_client.demo_pub.publish(labels)
    status = graph_client.wait_status(lambda s: s.subject == "bad-label")
    assert status.level == NodeStatus.WARN and "0 or 1" in status.message

    # Still serving, and the bad ones left no trace: the next good one is demonstration 2.
    graph_client.demo_pub.publish(demonstration_msg("good-2", records[1]))
    second = graph_client.wait_model(lambda m: m.last_demonstration_id == "good-2")
    assert second.demonstrations == first.demonstrations + 1 == 2
    assert learner.popen.poll() is None
    assert "rejected" in learner.output()


def test_unknown_strategy_is_refused_with_reason(learner, graph_client):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    from pbd_msgs.msg import NodeStatus

    bad = Parameter(name="strategy", value=ParameterValue(
        type=ParameterType.PARAMETER_STRING, string_value="no-such-strategy"))
    answer = graph_client.call(SetParameters, "/pbd/learner/set_parameters",
                               SetParameters.Request(parameters=[bad]))
    assert not answer.results[0].successful
    assert "unknown strategy 'no-such-strategy'" in answer.results[0].reason
    assert "paper" in answer.results[0].reason          # the valid names are listed
    graph_client.wait_status(
        lambda s: s.level == NodeStatus.WARN and "no-such-strategy" in s.message)
    current = graph_client.call(GetParameters, "/pbd/learner/get_parameters",
                                GetParameters.Request(names=["strategy"]))
    assert current.values[0].string_value == "paper"
    assert learner.popen.poll() is None


def test_pbd_param_gets_sets_and_reports_a_refusal(learner, pbd_exe):
    import subprocess

    def pbd(*args):
        return subprocess.run([pbd_exe, "param", *args], capture_output=True,
                              text=True, timeout=120)

    listed = pbd("list", "/pbd/learner")
    assert listed.returncode == 0
    assert {"strategy", "database", "fresh_start", "ask_features"} <= set(listed.stdout.split())
    # ros2 param get's shape: the type, then the value
    assert pbd("get", "/pbd/learner", "strategy").stdout == "String value is: paper\n"
    assert pbd("get", "/pbd/learner", "strategy", "--hide-type").stdout == "paper\n"
    refused = pbd("set", "/pbd/learner", "strategy", "nonsense")
    assert refused.returncode == 1 and "unknown strategy 'nonsense'" in refused.stdout
    read_only = pbd("set", "/pbd/learner", "database", "/tmp/elsewhere.sqlite3")
    assert read_only.returncode == 1 and "read-only" in read_only.stdout
    done = pbd("set", "/pbd/learner", "ask_features", "true")
    assert done.returncode == 0, done.stdout
    assert pbd("get", "/pbd/learner", "ask_features").stdout == "Boolean value is: True\n"
    assert pbd("get", "/pbd/no_such_node", "x", "--wait", "1").returncode == 2


def test_pbd_param_describe_and_dump_as_ros2param_prints_them(learner, pbd_exe):
    import subprocess

    import yaml

    from pbd_learner.nodes.learner_node import PARAMETERS

    def pbd(*args):
        return subprocess.run([pbd_exe, "param", *args], capture_output=True,
                              text=True, timeout=120)

    spec = {p.name: p for p in PARAMETERS}
    described = pbd("describe", "/pbd/learner", "database")
    assert described.returncode == 0, described.stderr
    assert described.stdout == ("Parameter name: database\n"
                                "  Type: string\n"
                                f"  Description: {spec['database'].description}\n"
                                "  Constraints:\n"
                                "    Read only: true\n")
    strategy = pbd("describe", "/pbd/learner", "strategy").stdout
    assert strategy.startswith("Parameter name: strategy\n  Type: string\n  Description: ")
    missing = pbd("describe", "/pbd/learner", "no_such_parameter")
    assert missing.returncode == 1 and "not set" in missing.stdout
    dumped = pbd("dump", "/pbd/learner")
    assert dumped.returncode == 0, dumped.stderr
    assert dumped.stdout.startswith("/pbd/learner:\n  ros__parameters:\n")
    parameters = yaml.safe_load(dumped.stdout)["/pbd/learner"]["ros__parameters"]
    assert parameters["strategy"] == "paper" and parameters["ask_features"] is True
    assert set(spec) <= set(parameters) and "use_sim_time" in parameters
    assert pbd("dump", "/pbd/no_such_node", "--wait", "1").returncode == 2
