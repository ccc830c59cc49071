r"""
Hostile and careless input to every service, action and topic of a running graph (issue 27).

Issue 27 found 15 of 88 hostile inputs taken, and console connections held open for
good. This probe sends the same kinds again, to the real graph of ``pbd launch pbd_sim
console.launch.yaml`` (world, observer, learner, proposer, executor, console; no arm, no
perception, session ``hostile-probe``, in a ROS domain and ROS_HOME of its own), from a
raw rclpy node:

- services: 10 MB ids and names, unknown blocks, places, scenes, questions,
  demonstrations and executions, scenes of 0 and of 205 blocks;
- actions: ``pick_place`` to place p9 or another scene, ``place_blocks`` with more blocks
  than places, ``execute_model`` of a revision never made, a cancel with nothing running;
- a request or goal of every service and action naming another session (``session_id``),
  and a reset naming a 10 MB one;
- topics: demonstrations with a 10 MB id or instructor, a copy of a stored one under a
  new id, one of another session, one breaking the declared schema; another session's
  model, verdict, execution report, scene, placement and question;
- a parameter set to a value it does not allow.

Each case is *refused* (the service or goal says no; on a topic, the node that should
refuse it reports a WARN naming it within 20 s) or *accepted*: an accepted case is a
failure. A refusal must quote at most 3,000 characters. After the cases: every node
still runs, the learner stores the one good demonstration and nothing else, no node
reports ERROR on /diagnostics, and every WARN has cleared (5 s after it, ``Health``).

Run from the repository top, in a shell of scripts/env.sh (about a minute); it prints a
line per case and writes the table to ``--out`` (results/robustness/hostile.md is its
home):

    python benchmarks/hostile_probe.py --out results/robustness/hostile.json
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
PBD = str(REPO / "pbd")
HUGE = "x" * 10_000_000
SHORT = 3000            # at most this many characters of a refusal (it quotes a prefix)
SESSION = "hostile-probe"
sys.path.insert(0, str(REPO / "tests" / "peers"))
from ros_domains import claim_ros_domain  # noqa: E402  (the test suite's domain locks)


class Probe:
    """The raw client: service calls, goals and publications, and what the nodes report."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from pbd_msgs.msg import Demonstration, DemonstrationHistory, ExecutionReport, NodeStatus
        from pbd_tools import graph
        from pbd_tools.qos import profile

        self.node, self.graph = node, graph
        self.statuses: list = []
        self.diagnostics: list = []
        self.history = None
        self.demonstrations: list = []
        node.create_subscription(NodeStatus, graph.STATUS.path, self.statuses.append,
                                 profile(graph.STATUS, 200))
        node.create_subscription(DiagnosticArray, graph.DIAGNOSTICS.path,
                                 self.diagnostics.append, profile(graph.DIAGNOSTICS, 200))
        node.create_subscription(DemonstrationHistory, graph.HISTORY.path,
                                 lambda m: setattr(self, "history", m), profile(graph.HISTORY))
        node.create_subscription(Demonstration, graph.DEMONSTRATIONS.path,
                                 self.demonstrations.append, profile(graph.DEMONSTRATIONS, 200))
        self.executions: list = []
        node.create_subscription(ExecutionReport, graph.EXECUTIONS.path, self.executions.append,
                                 profile(graph.EXECUTIONS, 50))
        self.publishers: dict = {}

    def spin_until(self, condition, timeout: float) -> bool:
        import rclpy

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return True
            rclpy.spin_once(self.node, timeout_sec=0.05)
        return bool(condition())

    def call(self, srv_type, name: str, request, timeout: float = 30.0):
        client = self.node.create_client(srv_type, name)
        try:
            if not self.spin_until(client.service_is_ready, timeout):
                raise RuntimeError(f"{name} not available")
            future = client.call_async(request)
            if not self.spin_until(future.done, timeout):
                raise RuntimeError(f"{name} did not answer within {timeout} s")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def goal(self, action_type, name: str, goal, timeout: float = 60.0):
        """Send a goal; return (accepted, result or None)."""
        from rclpy.action import ActionClient

        client = ActionClient(self.node, action_type, name)
        try:
            if not self.spin_until(client.server_is_ready, timeout):
                raise RuntimeError(f"{name} not available")
            sent = client.send_goal_async(goal)
            if not self.spin_until(sent.done, timeout):
                raise RuntimeError(f"{name}: no answer to the goal")
            handle = sent.result()
            if not handle.accepted:
                return False, None
            result = handle.get_result_async()
            if not self.spin_until(result.done, timeout):
                raise RuntimeError(f"{name}: no result within {timeout} s")
            return True, result.result().result
        finally:
            client.destroy()

    def publish(self, msg_type, topic, msg) -> None:
        from pbd_tools.qos import profile

        if topic.path not in self.publishers:
            self.publishers[topic.path] = self.node.create_publisher(
                msg_type, topic.path, profile(topic))
        self.publishers[topic.path].publish(msg)

    def warned(self, node: str, since: int, test=lambda s: True, timeout: float = 20.0):
        """Return the first WARN of ``node`` after status ``since`` that passes ``test``."""
        from pbd_msgs.msg import NodeStatus

        def found():
            return next((s for s in self.statuses[since:] if s.node == f"/pbd/{node}"
                         and s.level == NodeStatus.WARN and test(s)), None)
        self.spin_until(lambda: found() is not None, timeout)
        return found()


def good_demonstration(probe: Probe) -> str:
    """Demonstrate one scene rightly through the world and the observer; return its id."""
    from pbd_msgs.srv import FinishDemonstration, PlaceBlock, ResetScene
    from pbd_sim.matching_task import demonstrate, TASKS
    from pbd_sim.nodes.scene_msgs import scene_from_msg

    reset = probe.call(ResetScene, "/pbd/world/reset_scene",
                       ResetScene.Request(seed=11, requester="instructor"), timeout=120)
    scene = scene_from_msg(reset.scene)
    for block, place in demonstrate(scene, TASKS["task1"]).items():
        answer = probe.call(PlaceBlock, "/pbd/world/place_block", PlaceBlock.Request(
            block_id=block, place_id=place, placed_by="instructor", requester="instructor",
            scene_id=scene.scene_id))
        assert answer.success, answer.message
    for _ in range(100):    # the observer hears the placements on a topic: it may lag
        done = probe.call(FinishDemonstration, "/pbd/observer/finish", FinishDemonstration.Request(
            instructor="probe", scene_id=scene.scene_id, placements=len(scene.blocks)))
        if done.success or not done.busy:
            break
        probe.spin_until(lambda: False, 0.1)
    assert done.success, done.message
    # The executor executes the model of it at once: the world is its until the report.
    assert probe.spin_until(lambda: probe.executions, 120), "no execution of the model"
    return done.demonstration_id


def cases(probe: Probe, good_id: str):
    """Yield (name, target, refused, text) for every hostile input (module docstring)."""
    from action_msgs.srv import CancelGoal
    from pbd_msgs.action import ExecuteModel, PickPlace, PlaceBlocks
    from pbd_msgs.msg import (Demonstration, ExecutionReport, Judgment, Placement, Question,
                              Scene, SceneObject, TaskModel)
    from pbd_msgs.srv import (AnswerQuestion, FinishDemonstration, Judge, PlaceBlock,
                              ResetScene, RetractDemonstration)
    from pbd_tools import graph

    def service(name, target, srv_type, path, request, ok_field):
        answer = probe.call(srv_type, path, request)
        return name, target, not getattr(answer, ok_field), answer.message

    def action(name, target, action_type, path, goal):
        accepted, result = probe.goal(action_type, path, goal)
        text = "goal not accepted" if not accepted else getattr(
            result, "message", "") or getattr(getattr(result, "report", None), "message", "")
        success = accepted and (result.success if hasattr(result, "success")
                                else result.report.success)
        return name, target, not success, text

    def topic(name, node, msg_type, topic_, msg, subject_has: str):
        since = len(probe.statuses)
        probe.publish(msg_type, topic_, msg)
        status = probe.warned(node, since, lambda s: subject_has in s.subject
                              or subject_has in s.message)
        return name, f"{topic_.name} -> {node}", status is not None, (
            status.message if status else "no WARN within 20 s")

    def fresh_scene(seed: int):
        answer = probe.call(ResetScene, "/pbd/world/reset_scene",
                            ResetScene.Request(seed=seed, requester="instructor"))
        assert answer.success and answer.scene.blocks, answer.message
        return answer.scene

    def given(**fields) -> ResetScene.Request:
        scene = fresh_scene(12)
        for key, value in fields.items():
            setattr(scene, key, value(scene) if callable(value) else value)
        return ResetScene.Request(use_given_scene=True, scene=scene, requester="probe")

    yield service("reset: 10 MB request id", "world/reset_scene", ResetScene,
                  "/pbd/world/reset_scene", ResetScene.Request(seed=1, request_id=HUGE), "success")
    yield service("reset: 10 MB requester", "world/reset_scene", ResetScene,
                  "/pbd/world/reset_scene", ResetScene.Request(seed=1, requester=HUGE), "success")
    yield service("reset: a scene of 0 blocks", "world/reset_scene", ResetScene,
                  "/pbd/world/reset_scene", given(blocks=[]), "success")
    yield service("reset: a scene of 205 blocks", "world/reset_scene", ResetScene,
                  "/pbd/world/reset_scene", given(blocks=lambda scene: [
                      SceneObject(id=f"b{i}", kind=SceneObject.KIND_BLOCK,
                                  attributes=scene.blocks[0].attributes)
                      for i in range(205)]), "success")
    yield service("reset: a scene with a 10 MB id", "world/reset_scene", ResetScene,
                  "/pbd/world/reset_scene", given(scene_id=HUGE), "success")
    scene = fresh_scene(13)
    block, other = scene.blocks[0].id, scene.blocks[1].id
    for name, request in (
            ("place: unknown block b99", PlaceBlock.Request(block_id="b99", place_id="p0")),
            ("place: unknown place p9", PlaceBlock.Request(block_id=block, place_id="p9")),
            ("place: 10 MB block id", PlaceBlock.Request(block_id=HUGE, place_id="p0")),
            ("place: another scene", PlaceBlock.Request(block_id=block, place_id="p0",
                                                        scene_id="scene-seed1-other-1")),
            ("place: 10 MB requester", PlaceBlock.Request(block_id=block, place_id="p0",
                                                          requester=HUGE)),
            ("place: 10 MB placed_by", PlaceBlock.Request(block_id=block, place_id="p0",
                                                          placed_by=HUGE))):
        request.placed_by = request.placed_by or "instructor"
        yield service(name, "world/place_block", PlaceBlock, "/pbd/world/place_block",
                      request, "success")
    for name, goal in (("pick_place: place p9", PickPlace.Goal(block_id=other, place_id="p9")),
                       ("pick_place: another scene", PickPlace.Goal(
                           block_id=other, place_id="p0", scene_id="scene-seed1-other-1")),
                       ("pick_place: 10 MB request id", PickPlace.Goal(
                           block_id=other, place_id="p0", request_id=HUGE)),
                       ("pick_place: 10 MB placed_by", PickPlace.Goal(
                           block_id=other, place_id="p0", placed_by=HUGE))):
        yield action(name, "world/pick_place", PickPlace, "/pbd/world/pick_place", goal)
    yield action("place_blocks: 2 blocks, 1 place", "world/place_blocks", PlaceBlocks,
                 "/pbd/world/place_blocks",
                 PlaceBlocks.Goal(block_ids=[other, "b2"], place_ids=["p0"]))
    yield action("place_blocks: 10 MB block id", "world/place_blocks", PlaceBlocks,
                 "/pbd/world/place_blocks", PlaceBlocks.Goal(block_ids=[HUGE], place_ids=["p0"]))
    for name, request in (
            ("finish: 10 MB instructor", FinishDemonstration.Request(instructor=HUGE)),
            ("finish: 10 MB request id", FinishDemonstration.Request(request_id=HUGE)),
            ("finish: an unknown scene", FinishDemonstration.Request(
                instructor="probe", scene_id="scene-seed1-other-1")),
            ("finish: nothing placed", FinishDemonstration.Request(instructor="probe"))):
        yield service(name, "observer/finish", FinishDemonstration, "/pbd/observer/finish",
                      request, "success")
    for name, request in (("answer: unknown question", AnswerQuestion.Request(
                               question_id="question-999", answer="yes")),
                          ("answer: 10 MB question id", AnswerQuestion.Request(
                              question_id=HUGE, answer="yes")),
                          ("answer: 10 MB answer", AnswerQuestion.Request(
                              question_id="question-001", answer=HUGE))):
        yield service(name, "answer_question", AnswerQuestion, "/pbd/answer_question",
                      request, "accepted")
    for name, request in (("retract: unknown demonstration", RetractDemonstration.Request(
                               demonstration_id="demo-none")),
                          ("retract: 10 MB id", RetractDemonstration.Request(
                              demonstration_id=HUGE)),
                          ("retract: unknown block", RetractDemonstration.Request(
                              demonstration_id=good_id, block_id="b99"))):
        yield service(name, "retract_demonstration", RetractDemonstration,
                      "/pbd/retract_demonstration", request, "accepted")
    for name, request in (("judge: unknown execution", Judge.Request(execution_id="exec-none")),
                          ("judge: 10 MB execution id", Judge.Request(execution_id=HUGE)),
                          ("judge: 10 MB comment", Judge.Request(execution_id="exec-none",
                                                                 comment=HUGE))):
        yield service(name, "judge", Judge, "/pbd/judge", request, "accepted")
    yield action("execute_model: revision 999", "execute_model", ExecuteModel,
                 "/pbd/execute_model", ExecuteModel.Goal(revision=999))
    cancel = probe.call(CancelGoal, graph.EXECUTE_MODEL.cancel_service, CancelGoal.Request())
    yield ("cancel: nothing running", "execute_model cancel", not cancel.goals_canceling,
           f"return code {cancel.return_code}, {len(cancel.goals_canceling)} goals canceling")

    # Requests and goals of another session (another graph in this namespace): each
    # would be taken if it named none.
    other = "other-session"
    scene = fresh_scene(14)
    block = scene.blocks[0].id
    for name, target, srv_type, path, request, ok_field in (
            ("reset: another session", "world/reset_scene", ResetScene,
             "/pbd/world/reset_scene", ResetScene.Request(seed=2, requester="instructor",
                                                          session_id=other), "success"),
            ("reset: 10 MB session id", "world/reset_scene", ResetScene,
             "/pbd/world/reset_scene", ResetScene.Request(seed=2, requester="instructor",
                                                          session_id=HUGE), "success"),
            ("place: another session", "world/place_block", PlaceBlock,
             "/pbd/world/place_block", PlaceBlock.Request(
                 block_id=block, place_id="p0", placed_by="instructor", session_id=other),
             "success"),
            ("finish: another session", "observer/finish", FinishDemonstration,
             "/pbd/observer/finish", FinishDemonstration.Request(
                 instructor="probe", session_id=other), "success"),
            ("answer: another session", "answer_question", AnswerQuestion,
             "/pbd/answer_question", AnswerQuestion.Request(
                 question_id="question-001", answer="yes", session_id=other), "accepted"),
            ("retract: another session", "retract_demonstration", RetractDemonstration,
             "/pbd/retract_demonstration", RetractDemonstration.Request(
                 demonstration_id=good_id, session_id=other), "accepted"),
            ("judge: another session", "judge", Judge, "/pbd/judge", Judge.Request(
                execution_id="exec-none", session_id=other), "accepted")):
        yield service(name, target, srv_type, path, request, ok_field)
    for name, target, action_type, path, goal in (
            ("pick_place: another session", "world/pick_place", PickPlace,
             "/pbd/world/pick_place", PickPlace.Goal(block_id=block, place_id="p0",
                                                     session_id=other)),
            ("place_blocks: another session", "world/place_blocks", PlaceBlocks,
             "/pbd/world/place_blocks", PlaceBlocks.Goal(block_ids=[block], place_ids=["p0"],
                                                         session_id=other)),
            ("execute_model: another session", "execute_model", ExecuteModel,
             "/pbd/execute_model", ExecuteModel.Goal(session_id=other))):
        yield action(name, target, action_type, path, goal)

    good = next(d for d in probe.demonstrations if d.demonstration_id == good_id)

    def copy(**fields) -> Demonstration:
        msg = Demonstration(header=good.header, demonstration_id=good.demonstration_id,
                            scene_id=good.scene_id, instructor=good.instructor,
                            feature_names=list(good.feature_names),
                            instances=list(good.instances), session_id=good.session_id)
        for key, value in fields.items():
            setattr(msg, key, value)
        return msg

    yield topic("demonstration: 10 MB id", "learner", Demonstration, graph.DEMONSTRATIONS,
                copy(demonstration_id=HUGE, scene_id="scene-huge-id"), "x" * 20)
    yield topic("demonstration: 10 MB instructor", "learner", Demonstration,
                graph.DEMONSTRATIONS, copy(demonstration_id="demo-huge-instructor",
                                           scene_id="scene-huge-instructor", instructor=HUGE),
                "demo-huge-instructor")
    yield topic("demonstration: a copy under a new id, same scene", "learner", Demonstration,
                graph.DEMONSTRATIONS, copy(demonstration_id="demo-copy"), "demo-copy")
    yield topic("demonstration: another session", "learner", Demonstration,
                graph.DEMONSTRATIONS, copy(demonstration_id="demo-other", scene_id="scene-o",
                                           session_id="other-session"), "demo-other")
    yield topic("demonstration: breaks the schema", "learner", Demonstration,
                graph.DEMONSTRATIONS, copy(demonstration_id="demo-schema", scene_id="scene-s",
                                           feature_names=["object.nonsense"]), "demo-schema")
    yield topic("model: another session", "executor", TaskModel, graph.MODEL,
                TaskModel(revision=990, session_id="other-session"), "model 990")
    yield topic("verdict: another session", "executor", Judgment, graph.JUDGMENTS,
                Judgment(execution_id="exec-other", session_id="other-session"), "exec-other")
    yield topic("execution report: another session", "world", ExecutionReport,
                graph.EXECUTIONS, ExecutionReport(execution_id="exec-other-report",
                                                  session_id="other-session"),
                "exec-other-report")
    yield topic("scene: another session", "observer", Scene, graph.SCENE,
                Scene(scene_id="scene-other-world", session_id="other-session"),
                "scene-other-world")
    yield topic("placement: another session", "observer", Placement, graph.PLACEMENTS,
                Placement(scene_id="scene-other-world", block_id="b0", place_id="p0",
                          placed_by=Placement.PLACED_BY_INSTRUCTOR, success=True,
                          session_id="other-session"), "scene-other-world")
    yield topic("question: another session", "console", Question, graph.QUESTION,
                Question(question_id="question-other", kind=Question.KIND_FEATURE,
                         feature="block.color", session_id="other-session"),
                "question-other")
    yield parameter(probe)


def parameter(probe: Probe):
    """Set the learner's ``strategy`` to a value it does not allow."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    answer = probe.call(SetParameters, "/pbd/learner/set_parameters", SetParameters.Request(
        parameters=[Parameter(name="strategy", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value="bogus"))]))
    result = answer.results[0]
    return "parameter: strategy bogus", "learner set_parameters", not result.successful, \
        result.reason


def final_checks(probe: Probe, good_id: str, graph_proc) -> dict:
    """After the cases: stored demonstrations, ERRORs on /diagnostics, WARNs cleared."""
    from diagnostic_msgs.msg import DiagnosticStatus

    probe.spin_until(lambda: probe.history is not None, 20)
    stored = [d.demonstration_id for d in probe.history.demonstrations] if probe.history else None
    errors = sorted({s.name for a in probe.diagnostics for s in a.status
                     if s.level == DiagnosticStatus.ERROR})
    # every WARN clears: 5 s after the last refusal every node reports OK again
    start = len(probe.diagnostics)

    def all_ok() -> bool:
        latest = {}
        for array in probe.diagnostics[start:]:
            for s in array.status:
                latest[s.name] = s.level
        return len(latest) >= 5 and all(v == DiagnosticStatus.OK for v in latest.values())
    cleared = probe.spin_until(all_ok, 30)
    return {"stored": stored, "stored_only_the_good_one": stored == [good_id],
            "errors_on_diagnostics": errors, "warnings_cleared": cleared,
            "graph_still_running": graph_proc.poll() is None}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, help="write the cases and checks here (JSON)")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="hostile-probe-"))
    env = dict(os.environ, ROS_DOMAIN_ID=str(claim_ros_domain(90)), ROS_HOME=str(work),
               ROS_LOG_DIR=str(work / "log"), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    log = open(work / "graph.log", "w")
    graph_proc = subprocess.Popen(
        [PBD, "launch", "pbd_sim", "console.launch.yaml", "port:=0", "use_arm:=false",
         "perception:=false", f"session:={SESSION}", "respawn:=false"],
        stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    import rclpy

    rclpy.init()
    node = rclpy.create_node("hostile_probe")
    probe = Probe(node)
    started = time.monotonic()
    try:
        good_id = good_demonstration(probe)
        results = []
        for name, target, refused, text in cases(probe, good_id):
            short = len(text) <= SHORT
            results.append({"case": name, "target": target, "refused": refused,
                            "short_reply": short, "reply": text[:160]})
            print(f"{'refused ' if refused else 'ACCEPTED'} {'' if short else '(LONG) '}"
                  f"{name}: {text[:100]}", flush=True)
        checks = final_checks(probe, good_id, graph_proc)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        os.killpg(graph_proc.pid, signal.SIGINT)
        try:
            graph_proc.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(graph_proc.pid, signal.SIGKILL)
        log.close()
    text = (work / "graph.log").read_text(errors="replace")
    checks["tracebacks_in_graph_log"] = len(re.findall(r"^Traceback", text, re.MULTILINE))
    checks["nodes_died"] = re.findall(r"\[pbd launch\] (\S+): process has died", text)
    wrong = [r["case"] for r in results if not r["refused"] or not r["short_reply"]]
    summary = {"cases": len(results), "accepted_wrongly": len(wrong), "which": wrong,
               **checks, "seconds": round(time.monotonic() - started, 1)}
    print(json.dumps(summary), flush=True)
    if args.out:
        args.out.write_text(json.dumps({"summary": summary, "cases": results}, indent=1) + "\n")
    ok = (not wrong and checks["stored_only_the_good_one"] and not checks["errors_on_diagnostics"]
          and checks["warnings_cleared"] and checks["graph_still_running"]
          and not checks["nodes_died"] and not checks["tracebacks_in_graph_log"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
