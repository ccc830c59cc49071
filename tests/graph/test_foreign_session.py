"""
Two sessions in ONE namespace: every message naming the other session is refused, WARN.

Two graphs in one namespace hear each other (issue 27: each store held one of the
other's demonstrations, each executor ran the other's models). Demonstrations, models,
execution reports and verdicts name their teaching session (``session_id``); a node of
session A refuses one of session B with a WARN that names both, and keeps nothing of it.
Here a learner and an executor of session ``sess-a`` run as real processes, and the
test's node speaks for session ``sess-b`` in the same namespace (/pbd). Service requests
and action goals of another session: tests/graph/test_foreign_requests.py.
"""
from __future__ import annotations

import os
import sqlite3
import time

from conftest import demonstration_msg, node_command, task_records


def test_messages_of_another_session_are_refused_and_nothing_crosses(
        spawn, tmp_path, graph_client, ros_node, history):
    from pbd_msgs.msg import Judgment, NodeStatus, Question, TaskModel
    from pbd_tools import graph
    from pbd_tools.qos import profile

    questions: list = []
    ros_node.create_subscription(Question, graph.QUESTION.path, questions.append,
                                 profile(graph.QUESTION))

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    learner = spawn(node_command("pbd_learner", "learner", session="sess-a", strategy="exact",
                                 task="task1"), env=env)
    executor = spawn(node_command("pbd_sim", "executor", session="sess-a", use_arm=False,
                                  auto_execute=False), env=env)
    learner.wait_for_output("stored demonstrations")
    records = task_records(2)

    def refused(subject: str, session: str = "sess-b") -> NodeStatus:
        status = graph_client.wait_status(lambda s: s.subject == subject
                                          and f"of session '{session}'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message
        return status

    theirs = demonstration_msg("demo-b-1", records[0])
    theirs.session_id = "sess-b"
    graph_client.demo_pub.publish(theirs)
    refused("demo-b-1")
    ours = demonstration_msg("demo-a-1", records[1])
    ours.session_id = "sess-a"
    graph_client.demo_pub.publish(ours)
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "demo-a-1")
    assert model.demonstrations == 1 and model.session_id == "sess-a"
    # its history and its question name its session too (another graph's nodes refuse them)
    assert graph_client.spin_until(lambda: any(
        [d.demonstration_id for d in h.demonstrations] == ["demo-a-1"] for h in history), 30)
    assert {h.session_id for h in history} == {"sess-a"}
    assert graph_client.spin_until(lambda: questions, 30)
    assert {q.session_id for q in questions} == {"sess-a"}

    # the executor: another session's model is never taken, nor its verdict
    models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    models.publish(TaskModel(revision=99, session_id="sess-b", strategy="exact"))
    refused("model 99")
    verdicts = ros_node.create_publisher(Judgment, graph.JUDGMENTS.path, profile(graph.JUDGMENTS))
    verdicts.publish(Judgment(execution_id="exec-b-1", correct=True, session_id="sess-b"))
    refused("judgment of exec-b-1")

    # session A's store holds its own demonstration only
    store = tmp_path / "pbd" / "sessions" / "sess-a" / "learner.sqlite3"
    db = sqlite3.connect(f"{store.as_uri()}?mode=ro", uri=True)
    try:
        stored = [row[0] for row in db.execute("SELECT demonstration_id FROM demonstrations")]
    finally:
        db.close()
    assert stored == ["demo-a-1"]
    assert "model 99 received" not in executor.output()   # never taken as a model
    for node in (learner, executor):
        assert node.popen.poll() is None and "Traceback" not in node.output()


def test_world_proposer_and_console_refuse_another_sessions_messages(
        spawn, tmp_path, graph_client, ros_node):
    """
    The world, the proposer and the console of session A refuse B's messages (WARN).

    The world: B's report naming the execution that owns A's world does not end that
    ownership (a reset by anyone else is still refused as busy), nor does B's
    demonstration end A's demonstration in progress. The proposer: B's demonstration and
    model are never scored on or proposed for, B's learner's history never followed. The
    console: B's model, report, verdict, question and stored demonstrations never show on
    its page. Each refusal is a WARN that names both sessions.
    """
    import json
    import re
    import urllib.request

    from pbd_msgs.msg import (DemonstrationHistory, DemonstrationRecord, ExecutionReport,
                              Judgment, NodeStatus, Question, TaskModel)
    from pbd_msgs.srv import PlaceBlock, ResetScene
    from pbd_tools import graph
    from pbd_tools.qos import profile

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    world = spawn(node_command("pbd_sim", "world", session="sess-a", image_width=0,
                               image_height=0), env=env)
    proposer = spawn(node_command("pbd_sim", "proposer", session="sess-a"), env=env)
    console = spawn(node_command("pbd_sim", "console", session="sess-a", port=0,
                                 camera=False), env=env)
    url = re.search(r"teaching console: (http://127\.0\.0\.1:\d+/)",
                    console.wait_for_output("teaching console: http", timeout=60)).group(1)

    def refused(subject: str, node: str) -> NodeStatus:
        status = graph_client.wait_status(lambda s: s.subject == subject
                                          and s.node == f"/pbd/{node}"
                                          and "of session 'sess-b'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message
        return status

    # The world: the executor of A owns it; a report of B about that execution is refused.
    answer = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
        seed=3, requester="executor", request_id="exec-a-1"))
    assert answer.success, answer.message
    scene_id = answer.scene.scene_id
    assert answer.scene.session_id == "sess-a"    # its scenes name its session
    reports = ros_node.create_publisher(ExecutionReport, graph.EXECUTIONS.path,
                                        profile(graph.EXECUTIONS))
    reports.publish(ExecutionReport(execution_id="exec-a-1", scene_id=scene_id,
                                    session_id="sess-b"))
    refused("execution report exec-a-1", "world")
    refused("execution report exec-a-1", "console")
    busy = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                             ResetScene.Request(seed=4, requester="console"))
    assert not busy.success and busy.busy, busy.message        # A's execution still owns it
    reports.publish(ExecutionReport(execution_id="exec-a-1", scene_id=scene_id,
                                    session_id="sess-a"))      # A's own report ends it
    end = time.monotonic() + 30     # the world hears the report on a topic: it may lag
    while not graph_client.call(ResetScene, "/pbd/world/reset_scene",
                                ResetScene.Request(seed=5, requester="instructor")).success:
        assert time.monotonic() < end, "A's own report did not end A's execution's ownership"

    # A demonstration in progress in A's world is not ended by B's demonstration of it.
    scene = graph_client.call(ResetScene, "/pbd/world/reset_scene",
                              ResetScene.Request(seed=6, requester="instructor")).scene
    block, place = scene.blocks[0].id, scene.places[0].id
    placed = graph_client.call(PlaceBlock, "/pbd/world/place_block", PlaceBlock.Request(
        block_id=block, place_id=place, placed_by="instructor", requester="instructor"))
    assert placed.success, placed.message
    assert placed.placement.session_id == "sess-a"    # and its placements
    theirs = demonstration_msg("demo-b-1", task_records(1)[0])
    theirs.scene_id, theirs.session_id = scene.scene_id, "sess-b"
    graph_client.demo_pub.publish(theirs)
    refused("demonstration demo-b-1", "world")
    refused("demonstration 'demo-b-1'", "proposer")     # its name, as the learner says it
    busy = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
        seed=7, requester="executor", request_id="exec-a-2"))
    assert not busy.success and "in progress" in busy.message, busy.message

    # The proposer and the console: B's model is never taken.
    models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
    models.publish(TaskModel(revision=77, session_id="sess-b", strategy="exact",
                             last_demonstration_id="demo-b-1", demonstrations=1))
    refused("model 77", "proposer")
    refused("model 77", "console")
    verdicts = ros_node.create_publisher(Judgment, graph.JUDGMENTS.path, profile(graph.JUDGMENTS))
    verdicts.publish(Judgment(execution_id="exec-b-1", correct=True, session_id="sess-b"))
    refused("judgment of exec-b-1", "console")
    # B's learner's question and stored demonstrations never show on A's page either
    questions = ros_node.create_publisher(Question, graph.QUESTION.path, profile(graph.QUESTION))
    questions.publish(Question(question_id="question-001", kind=Question.KIND_FEATURE,
                               text="Does block.color matter?", feature="block.color",
                               session_id="sess-b"))
    refused("question question-001", "console")
    stored = ros_node.create_publisher(DemonstrationHistory, graph.HISTORY.path,
                                       profile(graph.HISTORY))
    stored.publish(DemonstrationHistory(session_id="sess-b", demonstrations=[
        DemonstrationRecord(demonstration_id="demo-b-1")]))
    refused("demonstration history", "console")
    refused("demonstration history", "proposer")
    with urllib.request.urlopen(url + "api/state", timeout=10) as reply:
        page = json.loads(reply.read())
    assert page["model"] is None, page["model"]                      # B's never shows
    assert page["question"] is None and not page["demonstration_history"], page
    assert [e["execution_id"] for e in page["executions"]] == ["exec-a-1"]   # A's own does
    for node in (world, proposer, console):
        assert node.popen.poll() is None and "Traceback" not in node.output()


def test_the_observer_refuses_another_sessions_scenes_and_placements(
        spawn, tmp_path, graph_client, ros_node):
    """
    The observer of session A never demonstrates from B's world (WARN for each message).

    Two worlds in one namespace both publish ``scene`` and ``placements``; before scenes
    and placements named their session, B's scene replaced A's current one in A's
    observer and B's placements counted among A's instructor's. Here A's scene and A's
    placements of every block, then B's scene and B's placement of one of A's blocks on
    another place: A's finish gives a demonstration of A's scene with A's placements.
    """
    from pbd_msgs.msg import Demonstration, NodeStatus, Placement, Scene
    from pbd_msgs.srv import FinishDemonstration
    from pbd_sim.matching_task import scene_from_seed, TASKS
    from pbd_sim.nodes.scene_msgs import scene_to_msg
    from pbd_tools import graph
    from pbd_tools.qos import profile

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    observer = spawn(node_command("pbd_sim", "observer", session="sess-a"), env=env)
    demos = []
    ros_node.create_subscription(Demonstration, graph.DEMONSTRATIONS.path, demos.append,
                                 profile(graph.DEMONSTRATIONS))
    ours, theirs = (scene_to_msg(scene_from_seed(TASKS["task1"], seed, scene_id=name))
                    for seed, name in ((11, "scene-a"), (12, "scene-b")))
    ours.session_id, theirs.session_id = "sess-a", "sess-b"
    # two worlds: one latched publisher each
    scene_pubs = [ros_node.create_publisher(Scene, graph.SCENE.path, profile(graph.SCENE))
                  for _ in range(2)]
    placements = ros_node.create_publisher(Placement, graph.PLACEMENTS.path,
                                           profile(graph.PLACEMENTS))

    def stamped(msg):
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        return msg

    def placement(block: str, place: str, session: str, scene_id: str = "scene-a"):
        return stamped(Placement(scene_id=scene_id, block_id=block, place_id=place,
                                 placed_by=Placement.PLACED_BY_INSTRUCTOR, success=True,
                                 session_id=session))

    def refused(subject: str) -> None:
        status = graph_client.wait_status(lambda s: s.subject == subject
                                          and s.node == "/pbd/observer"
                                          and "of session 'sess-b'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message

    assert graph_client.spin_until(lambda: all(
        pub.get_subscription_count() for pub in scene_pubs + [placements]), 60)
    scene_pubs[0].publish(stamped(ours))
    blocks, places = [b.id for b in ours.blocks], [q.id for q in ours.places]
    time.sleep(0.5)            # A's placements come after A's scene, as in A's world
    for block in blocks:
        placements.publish(placement(block, places[0], "sess-a"))
    time.sleep(0.5)
    scene_pubs[1].publish(stamped(theirs))
    refused("scene scene-b")
    placements.publish(placement(blocks[0], places[1], "sess-b"))
    refused(f"placement of {blocks[0]} in scene-a")

    end = time.monotonic() + 30
    while True:                # busy while the observer has not heard all of A's yet
        answer = graph_client.call(FinishDemonstration, graph.OBSERVER_FINISH.path,
                                   FinishDemonstration.Request(
                                       instructor="random", scene_id="scene-a",
                                       placements=len(blocks)))
        if answer.success or not answer.busy or time.monotonic() > end:
            break
        time.sleep(0.5)
    assert answer.success, answer.message
    assert graph_client.spin_until(lambda: demos, 30), "no demonstration published"
    demo = demos[-1]
    assert demo.scene_id == "scene-a" and demo.session_id == "sess-a"
    positives = {i.block_id: i.place_id for i in demo.instances if i.label == i.LABEL_POSITIVE}
    assert positives == {b: places[0] for b in blocks}, positives    # A's placements only
    assert observer.popen.poll() is None and "Traceback" not in observer.output()


def test_the_instructor_refuses_another_sessions_model_report_scene_and_proposal(
        spawn, tmp_path, graph_client, ros_node):
    """
    A scripted instructor of session A never waits on, judges or answers B's messages.

    Its model, execution report, scene, proposal and question subscriptions each refuse
    one that names session B with a WARN that names both (before scenes, proposals and
    questions named their session, B's world's scenes, B's proposer's proposals and B's
    learner's questions were taken as A's).
    """
    from pbd_msgs.msg import ExecutionReport, NodeStatus, Question, Scene, TaskModel
    from pbd_sim.matching_task import scene_from_seed, TASKS
    from pbd_sim.nodes.scene_msgs import scene_to_msg
    from pbd_tools import graph
    from pbd_tools.qos import profile

    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    # alone, it waits for the world's reset service: long enough for this test
    instructor = spawn(node_command("pbd_sim", "instructor", session="sess-a", task="task1",
                                    step_timeout=600.0), env=env)
    theirs = scene_to_msg(scene_from_seed(TASKS["task1"], 12, scene_id="scene-b"))
    theirs.session_id = "sess-b"
    sent = [(TaskModel, graph.MODEL, TaskModel(revision=5, session_id="sess-b"), "model"),
            (ExecutionReport, graph.EXECUTIONS,
             ExecutionReport(execution_id="exec-b-1", session_id="sess-b"), "execution"),
            (Scene, graph.SCENE, theirs, "scene"),
            (Scene, graph.PROPOSAL, theirs, "proposal"),
            (Question, graph.QUESTION, Question(question_id="question-001", session_id="sess-b",
                                                kind=Question.KIND_FEATURE,
                                                feature="block.color"), "question")]
    pubs = [ros_node.create_publisher(t, topic.path, profile(topic)) for t, topic, _, _ in sent]
    assert graph_client.spin_until(lambda: all(p.get_subscription_count() for p in pubs), 60)
    for pub, (_, _, msg, what) in zip(pubs, sent):
        pub.publish(msg)
        status = graph_client.wait_status(lambda s, what=what: s.node == "/pbd/instructor"
                                          and s.subject == what
                                          and "of session 'sess-b'" in s.message)
        assert status.level == NodeStatus.WARN, status
        assert "not of this one (sess-a)" in status.message, status.message
    assert instructor.popen.poll() is None and "Traceback" not in instructor.output()


def test_the_instructor_executor_and_console_name_their_session_in_their_calls(
        spawn, tmp_path, graph_client, ros_node):
    """
    The instructor's, the executor's and the console's calls to the world name their session.

    The test's node serves the world's ``reset_scene`` and ``place_blocks`` in place of a
    world: it keeps each request or goal it gets and refuses it, so that each client says
    so. A client that sent ``session_id`` empty would be taken by another graph's world in
    this namespace (tests/graph/test_foreign_requests.py: its servers refuse B's).
    """
    import re
    import threading
    import urllib.request

    from action_msgs.msg import GoalStatus
    from rclpy.action import ActionClient, ActionServer

    from pbd_learner.nodes.conversions import update_to_msg
    from pbd_learner.refinement import IncrementalLearner
    from pbd_msgs.action import ExecuteModel, PlaceBlocks
    from pbd_msgs.msg import TaskModel
    from pbd_msgs.srv import ResetScene
    from pbd_sim.matching_task import scene_from_seed, TASKS
    from pbd_sim.nodes.scene_msgs import scene_to_msg
    from pbd_tools import graph
    from pbd_tools.qos import profile

    resets, goals = [], []

    def reset(request, response):    # the executor's is taken, with a scene
        resets.append(request)
        response.success = request.requester in ("executor", "console")
        response.message = "the test's world"
        if response.success:
            response.scene = scene_to_msg(scene_from_seed(TASKS["task1"], 12,
                                                          scene_id="scene-t"))
        return response

    def place_blocks(goal_handle):   # and its goal refused
        goals.append(goal_handle.request)
        goal_handle.abort()
        return PlaceBlocks.Result(success=False, message="refused by the test's world")

    server = ros_node.create_service(ResetScene, graph.WORLD_RESET.path, reset)
    action = ActionServer(ros_node, PlaceBlocks, graph.PLACE_BLOCKS.path, place_blocks)
    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    try:
        instructor = spawn(node_command("pbd_sim", "instructor", session="sess-a",
                                        task="task1", step_timeout=600.0), env=env)
        assert graph_client.spin_until(lambda: resets, 60), "the instructor never reset"
        assert resets[0].requester == "instructor" and resets[0].session_id == "sess-a"
        instructor.stop()

        executor = spawn(node_command("pbd_sim", "executor", session="sess-a", use_arm=False,
                                      auto_execute=False, step_timeout=30.0), env=env)
        update = IncrementalLearner.replay(task_records(1, seed=5), "exact").last
        model = update_to_msg(update, strategy="exact", revision=1,
                              last_demonstration_id="demo-a-1")
        model.session_id = "sess-a"
        models = ros_node.create_publisher(TaskModel, graph.MODEL.path, profile(graph.MODEL))
        models.publish(model)
        executor.wait_for_output("model 1 received", timeout=60)
        resets.clear()
        client = ActionClient(ros_node, ExecuteModel, graph.EXECUTE_MODEL.path)
        assert graph_client.spin_until(client.server_is_ready, 60)
        sent = client.send_goal_async(ExecuteModel.Goal(revision=1, session_id="sess-a"))
        assert graph_client.spin_until(sent.done, 60) and sent.result().accepted
        result = sent.result().get_result_async()
        assert graph_client.spin_until(result.done, 120), "no result"
        assert result.result().status == GoalStatus.STATUS_ABORTED
        assert "the test's world" in result.result().result.report.message
        assert resets and all(r.requester == "executor" and r.session_id == "sess-a"
                              for r in resets), [(r.requester, r.session_id) for r in resets]
        assert goals and {g.session_id for g in goals} == {"sess-a"}
        assert {g.scene_id for g in goals} == {"scene-t"}
        ros_node.destroy_publisher(models)
        client.destroy()
        assert "Traceback" not in executor.output()

        # the console: its New scene button
        console = spawn(node_command("pbd_sim", "console", session="sess-a", port=0,
                                     camera=False), env=env)
        url = re.search(r"teaching console: (http://127\.0\.0\.1:\d+/)", console.wait_for_output(
            "teaching console: http", timeout=60)).group(1)
        resets.clear()
        press = urllib.request.Request(url + "api/new_scene", data=b"{}", method="POST",
                                       headers={"Content-Type": "application/json",
                                                "Origin": url.rstrip("/")})
        pressed = threading.Thread(target=lambda: urllib.request.urlopen(press, timeout=60))
        pressed.start()      # it waits for the console, which waits for this node's reset
        assert graph_client.spin_until(lambda: resets, 60), "the console never reset"
        pressed.join(60)
        assert resets[0].requester == "console" and resets[0].session_id == "sess-a"
    finally:
        action.destroy()
        ros_node.destroy_service(server)
