"""
Every bad input of issue 14, from a raw rclpy client to the real nodes: none crashes.

Against the real learner, proposer and observer: no node crashes, each refusal is on
/pbd/status with its reason, and the learner's state (stored demonstrations, model
revision) is unchanged -- a real demonstration afterwards is still learnt.
"""
from __future__ import annotations

import signal

import numpy as np
import pytest

from conftest import demonstration_msg, node_command, task_records
from malformed import malformed, MUTATIONS, StatusWatch, under_id

LEARNER, PROPOSER, OBSERVER = "/pbd/learner", "/pbd/proposer", "/pbd/observer"


@pytest.fixture(scope="module")
def records():
    return task_records(4, seed=21)


@pytest.fixture(scope="module")
def nodes(module_spawn, tmp_path_factory):
    db = tmp_path_factory.mktemp("bad-input") / "demos.sqlite3"
    children = {
        "learner": module_spawn(node_command("pbd_learner", "learner", database=db,
                                             fresh_start=True)),
        "proposer": module_spawn(node_command("pbd_sim", "proposer")),
        "observer": module_spawn(node_command("pbd_sim", "observer")),
    }
    children["learner"].wait_for_output("stored demonstrations")
    return children


@pytest.fixture(scope="module")
def watch(ros_node):
    return {name: StatusWatch(ros_node, name) for name in (LEARNER, PROPOSER, OBSERVER)}


@pytest.fixture(scope="module")
def diagnostics(ros_node):
    """Every DiagnosticStatus of the learner on /diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from pbd_tools import graph
    from pbd_tools.qos import profile

    seen: list = []
    ros_node.create_subscription(
        DiagnosticArray, graph.DIAGNOSTICS.path,
        lambda a: seen.extend(s for s in a.status if s.name == LEARNER),
        profile(graph.DIAGNOSTICS, 1000))
    return seen


def alive(nodes):
    return {name: child.popen.poll() for name, child in nodes.items()}


def test_the_observer_declares_the_matching_schema(nodes, ros_node, watch):
    from pbd_msgs.msg import FeatureSchema, NodeStatus
    from pbd_msgs.srv import FinishDemonstration
    from pbd_sim.nodes.observer_node import matching_schema
    from pbd_tools import graph
    from pbd_tools.qos import profile

    declared = watch[OBSERVER].wait(lambda s: "declared schema" in s.message)
    schemas: list = []
    ros_node.create_subscription(FeatureSchema, graph.SCHEMA.path, schemas.append,
                                 profile(graph.SCHEMA))
    assert ros_node.spin_until(lambda: schemas, 30)
    msg = schemas[-1]
    expected = matching_schema()
    assert declared.subject == msg.schema_id == expected.schema_id
    assert len(msg.feature_names) == 30 and msg.one_positive_per_block
    assert [d.name for d in msg.domains] == list(msg.feature_names)
    assert all(len(d.values) == 2 for d in msg.domains)
    assert list(msg.domains[msg.feature_names.index("place.outside_shape")].values) == [
        "rectangle", "ellipse"]
    learner = watch[LEARNER].wait(lambda s: s.subject == expected.schema_id)
    assert (learner.level == NodeStatus.OK
            and "30 features, one positive per block" in learner.message)
    # The observer refuses a finish with nothing to demonstrate, and stays up.
    client = ros_node.create_client(FinishDemonstration, graph.OBSERVER_FINISH.path)
    assert ros_node.spin_until(client.service_is_ready, 30)
    for instructor, words in (("x" * 100, "no scene"), ("x" * 10_000, "longer than 128")):
        future = client.call_async(FinishDemonstration.Request(instructor=instructor))
        assert ros_node.spin_until(future.done, 30)
        assert not future.result().success and words in future.result().message
    assert alive(nodes) == {"learner": None, "proposer": None, "observer": None}


def test_every_bad_demonstration_is_refused_and_changes_nothing(
        nodes, graph_client, watch, history, diagnostics, records):
    from diagnostic_msgs.msg import DiagnosticStatus
    from pbd_learner.nodes.schema_msgs import schema_to_msg
    from pbd_learner.schema import FeatureSchema
    from pbd_msgs.msg import FeatureDomain, FeatureSchema as FeatureSchemaMsg, NodeStatus
    from pbd_sim.nodes.observer_node import matching_schema
    from pbd_tools import graph
    from pbd_tools.qos import profile

    learner = watch[LEARNER]
    good = [demonstration_msg(r["demonstration_id"], r) for r in records]
    first_id = good[0].demonstration_id
    # The stray 31-column demonstration comes first: it must not fix the schema.
    stray, words = malformed(good[1], "stray_31_columns", "stray-first", np.random.default_rng(0))
    graph_client.demo_pub.publish(stray)
    refused = learner.wait(lambda s: s.subject == "stray-first")
    assert refused.level == NodeStatus.WARN and words in refused.message

    graph_client.demo_pub.publish(good[0])
    baseline = graph_client.wait_model(lambda m: m.last_demonstration_id == first_id)
    models = len(graph_client.models)
    rng = np.random.default_rng(14)
    for name in MUTATIONS:
        msg, words = malformed(good[1], name, f"bad-{name}", rng)
        start = len(learner.seen)
        graph_client.demo_pub.publish(msg)
        status = learner.wait(lambda s: s.subject == f"bad-{name}", after=start)
        assert status.level == NodeStatus.WARN, (name, status.message)
        assert words in status.message and "rejected" in status.message, (name, status.message)
        # The same WARN on /diagnostics, the standard health topic (a refusal, not a failure).
        assert graph_client.spin_until(lambda: any(
            d.level == DiagnosticStatus.WARN and d.message == status.message
            for d in diagnostics), 30), (name, status.message)

    # A known id with other content: refused loudly, naming both.
    start = len(learner.seen)
    graph_client.demo_pub.publish(under_id(good[2], first_id))
    status = learner.wait(lambda s: s.subject == first_id, after=start)
    assert status.level == NodeStatus.WARN
    assert (f"demonstration {first_id} is already stored with different content (instance 0 "
            "has other values); refused: ") in status.message
    assert good[2].scene_id in status.message and good[0].scene_id in status.message
    # The same id and content again (from someone else) is a quiet duplicate: nothing at all
    # is reported about it before the next refusal.
    again = under_id(good[0], first_id)
    again.instructor = "someone-else"
    start = len(learner.seen)
    graph_client.demo_pub.publish(again)
    marker, _ = malformed(good[1], "labels_all_0", "marker", rng)
    graph_client.demo_pub.publish(marker)
    learner.wait(lambda s: s.subject == "marker", after=start)
    assert [s.subject for s in learner.seen[start:]] == ["marker"]

    # Bad schemas are refused too, and the declared one stays.
    schema_pub = graph_client.node.create_publisher(FeatureSchemaMsg, graph.SCHEMA.path,
                                                    profile(graph.SCHEMA))
    broken = schema_to_msg(matching_schema())
    broken.domains = broken.domains[:-1] + [FeatureDomain(name="wrong", values=["a"])]
    other = schema_to_msg(FeatureSchema.make(list(stray.feature_names),
                                             [()] * len(stray.feature_names)))
    for msg, words in ((broken, "domain 29 is named 'wrong'"),
                       (other, "the stored demonstrations have other feature names")):
        start = len(learner.seen)
        schema_pub.publish(msg)
        status = learner.wait(lambda s: "schema refused" in s.message, after=start)
        assert status.level == NodeStatus.WARN and words in status.message
    graph_client.node.destroy_publisher(schema_pub)

    # Nothing changed: no model since the baseline, one stored demonstration.
    assert len(graph_client.models) == models
    assert graph_client.models[-1].revision == baseline.revision
    assert [d.demonstration_id for d in history[-1].demonstrations] == [first_id]
    # The proposer left them out without crashing (it reports what it leaves out).
    left_out = watch[PROPOSER].wait(lambda s: s.subject == "bad-empty_feature_names")
    assert left_out.level == NodeStatus.WARN and "left out" in left_out.message
    # And a real demonstration is learnt: the stray one poisoned nothing.
    graph_client.demo_pub.publish(good[1])
    second = graph_client.wait_model(lambda m: m.last_demonstration_id == good[1].demonstration_id)
    assert second.demonstrations == baseline.demonstrations + 1 == 2
    assert alive(nodes) == {"learner": None, "proposer": None, "observer": None}


def test_a_restarted_proposer_survives_the_bad_demonstrations_still_latched(
        nodes, module_spawn, graph_client, watch, records):
    from pbd_msgs.msg import NodeStatus

    bad, _ = malformed(demonstration_msg("p-good", records[3]), "empty_feature_names",
                       "latched-empty-names", np.random.default_rng(1))
    graph_client.demo_pub.publish(bad)      # latched: re-sent to the restarted proposer
    watch[PROPOSER].wait(lambda s: s.subject == "latched-empty-names")
    nodes["proposer"].send_signal(signal.SIGKILL)
    nodes["proposer"].wait(30)
    start = len(watch[PROPOSER].seen)
    nodes["proposer"] = module_spawn(node_command("pbd_sim", "proposer"))
    again = watch[PROPOSER].wait(lambda s: s.subject == "latched-empty-names", after=start)
    assert again.level == NodeStatus.WARN and "left out" in again.message
    # Every other latched bad one was met again too, and the proposer is still up.
    assert nodes["proposer"].popen.poll() is None
    assert "Traceback" not in nodes["proposer"].output()


def test_a_huge_demonstration_is_refused_by_its_size_while_services_answer(
        nodes, graph_client, watch, history, records):
    from pbd_msgs.msg import Demonstration, Instance, NodeStatus
    from pbd_msgs.srv import AnswerQuestion
    from pbd_tools import graph

    good = demonstration_msg("x", records[0])
    values = list(good.instances[0].values)
    huge = Demonstration(demonstration_id="huge-100k", scene_id="huge", instructor="test",
                         feature_names=list(good.feature_names),
                         instances=[Instance(block_id=f"b{i}", place_id="p0", values=values,
                                             label=1) for i in range(100_000)])
    # the learner's latched history (this test may be the module's first on its worker)
    assert graph_client.spin_until(lambda: history, 30)
    models, stored = len(graph_client.models), len(history[-1].demonstrations)
    start = len(watch[LEARNER].seen)
    client = graph_client.node.create_client(AnswerQuestion, graph.ANSWER_QUESTION.path)
    assert graph_client.spin_until(client.service_is_ready, 30)
    graph_client.demo_pub.publish(huge)
    # The learner answers a call while it has the huge message to deal with.
    future = client.call_async(AnswerQuestion.Request(question_id="q-none", answer="yes"))
    assert graph_client.spin_until(future.done, 60), "the learner answered no call"
    assert not future.result().accepted and "no open question q-none" in future.result().message
    status = watch[LEARNER].wait(lambda s: s.subject == "huge-100k", timeout=120, after=start)
    assert status.level == NodeStatus.WARN
    assert "100000 instances, more than max_instances (2000)" in status.message
    assert len(graph_client.models) == models and len(history[-1].demonstrations) == stored
    left_out = watch[PROPOSER].wait(lambda s: s.subject == "huge-100k", timeout=120)
    assert "more than max_instances" in left_out.message
    # Still learning: the next real demonstration is taken.
    graph_client.demo_pub.publish(demonstration_msg("after-huge", records[2]))
    graph_client.wait_model(lambda m: m.last_demonstration_id == "after-huge")
    assert alive(nodes) == {"learner": None, "proposer": None, "observer": None}


def test_a_demonstration_of_another_pbd_msgs_version_is_refused_not_a_crash(
        nodes, graph_client, watch, history, records):
    """
    DDS matches types by name: bytes of the Demonstration before ``scores`` was added.

    The same message serialized without its last field (the empty ``scores`` sequence)
    is what a node built from the older pbd_msgs publishes in the same domain.
    """
    from rclpy.serialization import serialize_message

    from pbd_msgs.msg import NodeStatus

    old = serialize_message(demonstration_msg("old-version", records[3]))[:-4]
    # the learner's latched history (this test may be the module's first on its worker)
    assert graph_client.spin_until(lambda: history, 30)
    models, stored = len(graph_client.models), len(history[-1].demonstrations)
    starts = {name: len(watch[name].seen) for name in (LEARNER, PROPOSER)}
    graph_client.demo_pub.publish(old)          # rclpy publishes serialized bytes as they are
    for name in (LEARNER, PROPOSER):
        status = watch[name].wait(lambda s: "old-version" in s.message, after=starts[name])
        assert status.level == NodeStatus.WARN, status.message
        assert (f"unreadable demonstration: {len(old)} bytes under id 'old-version' are not a "
                "Demonstration of this pbd_msgs") in status.message, status.message
    graph_client.demo_pub.publish(demonstration_msg("after-old", records[3]))
    graph_client.wait_model(lambda m: m.last_demonstration_id == "after-old")
    assert len(graph_client.models) == models + 1
    assert graph_client.spin_until(lambda: len(history[-1].demonstrations) == stored + 1, 30)
    assert alive(nodes) == {"learner": None, "proposer": None, "observer": None}


def test_the_size_and_id_are_read_from_the_bytes_without_building_the_message():
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Header

    from pbd_learner.nodes.schema_msgs import peek_demonstration
    from pbd_msgs.msg import Demonstration, Instance

    rng = np.random.default_rng(3)
    for _ in range(200):
        def text():
            return "é" * int(rng.integers(0, 3)) + "x" * int(rng.integers(0, 9))
        msg = Demonstration(
            header=Header(frame_id=text()), demonstration_id=text(), scene_id=text(),
            instructor=text(), feature_names=[text() for _ in range(int(rng.integers(0, 6)))],
            instances=[Instance(block_id=text(), values=[text()])] * int(rng.integers(0, 7)))
        assert peek_demonstration(serialize_message(msg)) == (msg.demonstration_id,
                                                              len(msg.instances))
    with pytest.raises(ValueError):
        peek_demonstration(b"\x00\x01\x00\x00\x00")
