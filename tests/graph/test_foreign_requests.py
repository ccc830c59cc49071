"""
Two sessions in ONE namespace: every service request and action goal naming the other is refused.

Messages name their teaching session (tests/graph/test_foreign_session.py); so do the
requests of the graph's six services (reset_scene, place_block, finish, judge,
answer_question, retract_demonstration) and the goals of its three actions (pick_place,
place_blocks, execute_model). A server of session A refuses one of session B: not
accepted (success and busy false), the reason as its message, a WARN on /pbd/status and
/diagnostics, and nothing of its state changed; an action goal is aborted with the
reason in its result, as one meant for another scene is. A request naming A, or no
session (a person's ``ros2 service call``), is taken; a ``session_id`` that is no session
id at all is refused, quoted in part only.

One graph of session ``sess-a`` (world, observer, executor by hand, exact learner) serves
every test of the module; the test's node speaks for ``sess-b`` as well as for ``sess-a``,
with raw rclpy clients and the generated pbd_msgs types.
"""
from __future__ import annotations

from dataclasses import dataclass
import os
import time

import pytest

from conftest import demonstration_msg, node_command, task_records

OURS, THEIRS = "sess-a", "sess-b"


def _reason(what: str) -> str:
    """Return the refusal of ``what`` naming session B, as the server words it."""
    return f"{what} is of session '{THEIRS}', not of this one ({OURS}): refused"


@dataclass
class GraphA:
    """The module's graph of session A and what the test's node hears of it."""

    client: object              # conftest's GraphClient
    nodes: list
    diagnostics: list           # DiagnosticArray messages on /diagnostics
    scenes: list                # /pbd/scene
    placements: list            # /pbd/placements
    demonstrations: list        # /pbd/demonstrations
    judgments: list             # /pbd/judgments
    model: object               # the learner's model of demonstration demo-a-1
    execution: object           # the ExecutionReport of one execution of it, asked by A

    def call(self, srv_type, name: str, request):
        """Call ``name`` once and return its answer."""
        return self.client.call(srv_type, name, request)

    def goal(self, action_type, name: str, goal, timeout: float = 120.0):
        """Send ``goal`` to the action ``name``; return its (status, result)."""
        from rclpy.action import ActionClient

        spin_until = self.client.spin_until
        client = ActionClient(self.client.node, action_type, name)
        try:
            assert spin_until(client.server_is_ready, 60), f"no {name} server"
            sent = client.send_goal_async(goal)
            assert spin_until(sent.done, 60), f"{name} did not answer the goal"
            handle = sent.result()
            assert handle.accepted, f"{name} rejected the goal"
            result = handle.get_result_async()
            assert spin_until(result.done, timeout), f"no result from {name}"
            return result.result().status, result.result().result
        finally:
            client.destroy()

    def reset(self, seed: int, session: str = OURS):
        """Load a new scene (retried while an execution still owns the world)."""
        from pbd_msgs.srv import ResetScene

        end = time.monotonic() + 60
        while True:
            answer = self.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
                seed=seed, requester="instructor", session_id=session))
            if answer.success or not answer.busy or time.monotonic() > end:
                assert answer.success, answer.message
                return answer.scene
            self.client.spin_until(lambda: False, 0.2)

    def world_goal_refused(self, action_type, name: str, goal, what: str):
        """Send the world B's ``goal``: aborted with B's refusal, nothing placed; its result."""
        from action_msgs.msg import GoalStatus

        status, result = self.goal(action_type, name, goal)
        assert status == GoalStatus.STATUS_ABORTED and not result.success
        self.refused("world", what, result.message)
        self.settle()
        assert not self.placements
        return result

    def fresh_scene(self, seed: int):
        """Load scene ``seed`` and forget the placements and reports heard before it."""
        scene = self.reset(seed)
        self.placements.clear()
        self.clear()
        return scene

    def settle(self, seconds: float = 1.0) -> None:
        """Spin ``seconds``: whatever a server published meanwhile has arrived."""
        self.client.spin_until(lambda: False, seconds)

    def clear(self) -> None:
        """Forget the reports heard so far (each test looks for its own refusal)."""
        self.client.statuses.clear()
        self.diagnostics.clear()

    def refused(self, node: str, what: str, message: str) -> None:
        """Check ``message`` is B's refusal of ``what``, a WARN of ``node`` on both topics."""
        from diagnostic_msgs.msg import DiagnosticStatus
        from pbd_msgs.msg import NodeStatus

        reason = _reason(what)
        assert message == reason, message
        status = self.client.wait_status(lambda s: s.node == f"/pbd/{node}"
                                         and s.message == reason)
        assert status.level == NodeStatus.WARN and status.subject == what, status
        assert self.client.spin_until(lambda: any(
            d.name == f"/pbd/{node}" and d.level == DiagnosticStatus.WARN
            and d.message == reason for a in self.diagnostics for d in a.status), 30), \
            f"no WARN of /pbd/{node} on /diagnostics saying {reason!r}"


@pytest.fixture(scope="module")
def graph_a(module_spawn, graph_client, tmp_path_factory):
    """Session A's graph, its model of one demonstration and one execution A asked for."""
    from action_msgs.msg import GoalStatus
    from diagnostic_msgs.msg import DiagnosticArray
    from pbd_msgs.action import ExecuteModel
    from pbd_msgs.msg import Demonstration, Judgment, Placement, Scene
    from pbd_tools import graph
    from pbd_tools.qos import profile

    node = graph_client.node
    heard = {name: [] for name in ("diagnostics", "scenes", "placements", "demonstrations",
                                   "judgments")}
    node.create_subscription(DiagnosticArray, "/diagnostics", heard["diagnostics"].append, 100)
    for msg_type, topic, name in ((Scene, graph.SCENE, "scenes"),
                                  (Placement, graph.PLACEMENTS, "placements"),
                                  (Demonstration, graph.DEMONSTRATIONS, "demonstrations"),
                                  (Judgment, graph.JUDGMENTS, "judgments")):
        node.create_subscription(msg_type, topic.path, heard[name].append,
                                 profile(topic, 100))
    env = {**os.environ, "ROS_HOME": str(tmp_path_factory.mktemp("ros-home"))}
    nodes = [module_spawn(node_command("pbd_sim", "world", session=OURS, image_width=0,
                                       image_height=0), env=env),
             module_spawn(node_command("pbd_sim", "observer", session=OURS), env=env),
             module_spawn(node_command("pbd_sim", "executor", session=OURS, use_arm=False,
                                       auto_execute=False), env=env),
             module_spawn(node_command("pbd_learner", "learner", session=OURS,
                                       strategy="exact", task="task1"), env=env)]
    nodes[0].wait_for_output("tabletop ready", timeout=60)
    nodes[3].wait_for_output("stored demonstrations", timeout=60)
    demo = demonstration_msg("demo-a-1", task_records(1, seed=5)[0])
    demo.session_id = OURS
    graph_client.demo_pub.publish(demo)
    model = graph_client.wait_model(lambda m: m.last_demonstration_id == "demo-a-1")
    nodes[2].wait_for_output(f"model {model.revision} received", timeout=60)
    a = GraphA(graph_client, nodes, model=model, execution=None, **heard)
    status, result = a.goal(ExecuteModel, graph.EXECUTE_MODEL.path, ExecuteModel.Goal(
        revision=model.revision, session_id=OURS))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.report.message
    a.execution = result.report
    assert a.execution.session_id == OURS and a.execution.execution_id
    yield a
    for child in nodes:
        assert child.popen.poll() is None and "Traceback" not in child.output()


def test_a_reset_of_another_session_loads_nothing(graph_a):
    from pbd_msgs.srv import ResetScene

    shown = graph_a.reset(seed=21)
    graph_a.clear()
    answer = graph_a.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
        seed=22, requester="instructor", session_id=THEIRS))
    assert not answer.success and not answer.busy and not answer.scene.scene_id
    graph_a.refused("world", "reset_scene request", answer.message)
    graph_a.settle()
    assert graph_a.scenes[-1].scene_id == shown.scene_id     # the world shows the same scene
    # the same call naming A, or no session (by hand), is taken
    ours = graph_a.reset(seed=22)
    assert ours.scene_id != shown.scene_id and ours.session_id == OURS
    assert graph_a.reset(seed=23, session="").scene_id not in (shown.scene_id, ours.scene_id)


def test_a_placement_of_another_session_moves_nothing(graph_a):
    from pbd_msgs.msg import Placement
    from pbd_msgs.srv import PlaceBlock

    scene = graph_a.fresh_scene(seed=31)
    block, place = scene.blocks[0].id, scene.places[0].id

    def request(session: str) -> PlaceBlock.Request:
        return PlaceBlock.Request(block_id=block, place_id=place, scene_id=scene.scene_id,
                                  placed_by=Placement.PLACED_BY_ROBOT, requester="instructor",
                                  request_id=f"place-{session}", session_id=session)

    answer = graph_a.call(PlaceBlock, "/pbd/world/place_block", request(THEIRS))
    assert not answer.success and not answer.busy and not answer.placement.block_id
    graph_a.refused("world", "place_block request", answer.message)
    graph_a.settle()
    assert not graph_a.placements                       # nothing was moved
    # A's own placement of the same block is taken: the refused one placed nothing
    ours = graph_a.call(PlaceBlock, "/pbd/world/place_block", request(OURS))
    assert ours.success, ours.message
    assert graph_a.client.spin_until(lambda: [p.block_id for p in graph_a.placements]
                                     == [block], 30)


def test_a_pick_place_goal_of_another_session_is_aborted_with_the_reason(graph_a):
    from action_msgs.msg import GoalStatus
    from pbd_msgs.action import PickPlace
    from pbd_msgs.msg import Placement

    scene = graph_a.fresh_scene(seed=41)
    block, place = scene.blocks[1].id, scene.places[1].id

    def goal(session: str) -> PickPlace.Goal:
        return PickPlace.Goal(block_id=block, place_id=place, scene_id=scene.scene_id,
                              placed_by=Placement.PLACED_BY_ROBOT, use_arm=False,
                              request_id=f"pick-{session}", session_id=session)

    assert not graph_a.world_goal_refused(PickPlace, "/pbd/world/pick_place", goal(THEIRS),
                                          "pick_place goal").moved
    status, result = graph_a.goal(PickPlace, "/pbd/world/pick_place", goal(""))   # by hand
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
    assert result.placement.block_id == block


def test_a_place_blocks_goal_of_another_session_makes_no_move(graph_a):
    from action_msgs.msg import GoalStatus
    from pbd_msgs.action import PlaceBlocks
    from pbd_msgs.msg import Placement

    scene = graph_a.fresh_scene(seed=51)
    blocks, place = [b.id for b in scene.blocks[:2]], scene.places[0].id

    def goal(session: str) -> PlaceBlocks.Goal:
        return PlaceBlocks.Goal(block_ids=blocks, place_ids=[place] * 2, use_arm=False,
                                placed_by=Placement.PLACED_BY_ROBOT, scene_id=scene.scene_id,
                                request_id=f"blocks-{session}", session_id=session)

    assert not graph_a.world_goal_refused(PlaceBlocks, "/pbd/world/place_blocks", goal(THEIRS),
                                          "place_blocks goal").moves
    status, result = graph_a.goal(PlaceBlocks, "/pbd/world/place_blocks", goal(OURS))
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
    assert [m.block_id for m in result.moves if m.success] == blocks


def test_a_finish_of_another_session_demonstrates_nothing(graph_a):
    from pbd_msgs.msg import Placement
    from pbd_msgs.srv import FinishDemonstration, PlaceBlock

    scene = graph_a.reset(seed=61)
    for block in scene.blocks:     # A's instructor places every block
        placed = graph_a.call(PlaceBlock, "/pbd/world/place_block", PlaceBlock.Request(
            block_id=block.id, place_id=scene.places[0].id, scene_id=scene.scene_id,
            placed_by=Placement.PLACED_BY_INSTRUCTOR, requester="instructor",
            session_id=OURS))
        assert placed.success, placed.message
    graph_a.demonstrations.clear()
    graph_a.clear()

    def request(session: str) -> FinishDemonstration.Request:
        return FinishDemonstration.Request(instructor="random", scene_id=scene.scene_id,
                                           placements=len(scene.blocks), session_id=session,
                                           request_id=f"finish-{scene.scene_id}-{session}")

    answer = graph_a.call(FinishDemonstration, "/pbd/observer/finish", request(THEIRS))
    assert not answer.success and not answer.busy and not answer.demonstration_id
    graph_a.refused("observer", "finish request", answer.message)
    graph_a.settle()
    assert not graph_a.demonstrations                    # no demonstration finished
    end = time.monotonic() + 30
    while True:          # busy while the observer has not heard all of A's placements yet
        answer = graph_a.call(FinishDemonstration, "/pbd/observer/finish", request(OURS))
        if answer.success or not answer.busy or time.monotonic() > end:
            break
        graph_a.settle(0.5)
    assert answer.success, answer.message
    assert graph_a.client.spin_until(lambda: graph_a.demonstrations, 30)
    demo = graph_a.demonstrations[-1]
    assert demo.scene_id == scene.scene_id and demo.session_id == OURS


def test_an_execute_model_goal_of_another_session_executes_nothing(graph_a):
    from action_msgs.msg import GoalStatus
    from pbd_msgs.action import ExecuteModel

    shown = graph_a.reset(seed=71)
    executions = len(graph_a.client.executions)
    graph_a.clear()
    status, result = graph_a.goal(ExecuteModel, "/pbd/execute_model", ExecuteModel.Goal(
        revision=graph_a.model.revision, session_id=THEIRS))
    assert status == GoalStatus.STATUS_ABORTED, result.report.message
    assert not result.report.execution_id and not result.report.placements
    graph_a.refused("executor", "execute_model goal", result.report.message)
    graph_a.settle()
    assert len(graph_a.client.executions) == executions          # no report
    assert graph_a.scenes[-1].scene_id == shown.scene_id         # no refreshed scene
    # A's own goal was executed (the module's fixture); one naming no session is too
    assert graph_a.execution.model_revision == graph_a.model.revision
    status, result = graph_a.goal(ExecuteModel, "/pbd/execute_model", ExecuteModel.Goal(
        revision=graph_a.model.revision))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.report.message
    assert result.report.execution_id not in ("", graph_a.execution.execution_id)


def test_a_verdict_of_another_session_is_not_stored(graph_a):
    from pbd_msgs.srv import Judge

    execution_id = graph_a.execution.execution_id
    graph_a.judgments.clear()
    graph_a.clear()

    def request(session: str) -> Judge.Request:
        return Judge.Request(execution_id=execution_id, correct=True, comment="fine",
                             session_id=session)

    answer = graph_a.call(Judge, "/pbd/judge", request(THEIRS))
    assert not answer.accepted
    graph_a.refused("executor", "judge request", answer.message)
    graph_a.settle()
    assert not graph_a.judgments                         # no verdict stored or published
    ours = graph_a.call(Judge, "/pbd/judge", request(OURS))
    assert ours.accepted, ours.message
    assert "nothing changed" not in ours.message         # the first verdict on it
    assert graph_a.client.spin_until(lambda: [j.execution_id for j in graph_a.judgments
                                              if j.session_id == OURS] == [execution_id], 30)


def test_an_answer_of_another_session_is_refused_before_the_learner_reads_it(graph_a):
    from pbd_msgs.srv import AnswerQuestion

    graph_a.settle()
    models = len(graph_a.client.models)
    graph_a.clear()
    answer = graph_a.call(AnswerQuestion, "/pbd/answer_question", AnswerQuestion.Request(
        question_id="question-001", answer="yes", session_id=THEIRS))
    assert not answer.accepted
    graph_a.refused("learner", "answer request", answer.message)
    # A's own answer reaches the learner, which finds no such open question
    ours = graph_a.call(AnswerQuestion, "/pbd/answer_question", AnswerQuestion.Request(
        question_id="question-001", answer="yes", session_id=OURS))
    assert not ours.accepted and "question-001" in ours.message, ours.message
    assert OURS not in ours.message
    graph_a.settle()
    assert len(graph_a.client.models) == models          # no new model revision


def test_a_retraction_of_another_session_takes_nothing_back(graph_a):
    from pbd_msgs.srv import RetractDemonstration

    graph_a.settle()
    models = len(graph_a.client.models)
    graph_a.clear()

    def request(session: str, restore: bool = False) -> RetractDemonstration.Request:
        return RetractDemonstration.Request(demonstration_id="demo-a-1", restore=restore,
                                            session_id=session)

    answer = graph_a.call(RetractDemonstration, "/pbd/retract_demonstration", request(THEIRS))
    assert not answer.accepted
    graph_a.refused("learner", "retract request", answer.message)
    graph_a.settle()
    assert len(graph_a.client.models) == models           # not relearnt without it
    ours = graph_a.call(RetractDemonstration, "/pbd/retract_demonstration", request(OURS))
    assert ours.accepted and "already" not in ours.message, ours.message
    back = graph_a.call(RetractDemonstration, "/pbd/retract_demonstration",
                        request(OURS, restore=True))
    assert back.accepted and "already" not in back.message, back.message


def test_a_malformed_session_id_is_refused_and_quoted_in_part_only(graph_a):
    from pbd_msgs.srv import Judge, ResetScene

    shown = graph_a.reset(seed=81)
    huge = "x" * 100_000
    for session in (huge, "../sess-a", ".hidden"):
        answer = graph_a.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(
            seed=82, requester="instructor", session_id=session))
        assert not answer.success and not answer.busy, answer.message
        assert answer.message.startswith("reset_scene request refused: bad session id")
        assert len(answer.message) < 300, len(answer.message)
    judged = graph_a.call(Judge, "/pbd/judge", Judge.Request(
        execution_id=graph_a.execution.execution_id, correct=False, session_id=huge))
    assert not judged.accepted and "bad session id" in judged.message
    assert "100000 characters" in judged.message and len(judged.message) < 300
    graph_a.settle()
    assert graph_a.scenes[-1].scene_id == shown.scene_id
