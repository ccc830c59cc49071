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
    assert status.level == NodeStatus.ERROR
    assert "instance 3 has 28 values, expected 30" in status.message

    empty = Demonstration(demonstration_id="bad-empty", feature_names=list(records[1]["features"]))
    graph_client.demo_pub.publish(empty)
    status = graph_client.wait_status(lambda s: s.subject == "bad-empty")
    assert status.level == NodeStatus.ERROR and "at least one instance" in status.message

    labels = demonstration_msg("bad-label", records[1])
    labels.instances[0].label = 7
    graph_client.demo_pub.publish(labels)
    status = graph_client.wait_status(lambda s: s.subject == "bad-label")
    assert status.level == NodeStatus.ERROR and "0 or 1" in status.message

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
    graph_client.wait_status(lambda s: s.level == NodeStatus.ERROR and "no-such-strategy" in s.message)
    current = graph_client.call(GetParameters, "/pbd/learner/get_parameters",
                                GetParameters.Request(names=["strategy"]))
    assert current.values[0].string_value == "paper"
    assert learner.popen.poll() is None


def test_pbd_param_gets_sets_and_reports_a_refusal(learner):
    import subprocess

    from conftest import INSTALL

    def pbd(*args):   # the installed pbd: ./pbd would check the set-up first, every call
        return subprocess.run([str(INSTALL / "pbd_tools" / "lib" / "pbd_tools" / "pbd"),
                               "param", *args], capture_output=True, text=True, timeout=120)

    listed = pbd("list", "/pbd/learner")
    assert listed.returncode == 0
    assert {"strategy", "database", "fresh_start", "ask_features"} <= set(listed.stdout.split())
    assert pbd("get", "/pbd/learner", "strategy").stdout.strip() == "'paper'"
    refused = pbd("set", "/pbd/learner", "strategy", "nonsense")
    assert refused.returncode == 1 and "unknown strategy 'nonsense'" in refused.stdout
    read_only = pbd("set", "/pbd/learner", "database", "/tmp/elsewhere.sqlite3")
    assert read_only.returncode == 1 and "read-only" in read_only.stdout
    done = pbd("set", "/pbd/learner", "ask_features", "true")
    assert done.returncode == 0, done.stdout
    assert pbd("get", "/pbd/learner", "ask_features").stdout.strip() == "True"
    assert pbd("get", "/pbd/no_such_node", "x", "--wait", "1").returncode == 2
