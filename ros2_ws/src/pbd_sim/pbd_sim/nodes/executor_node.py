"""
The executor node: the robot carries out each new task model, and takes the verdict.

Every execution is a goal of its ``execute_model`` action (docs/graph.md#actions): it refreshes
the world with a new scene, decides a place per block from the model's tree
(:mod:`pbd_sim.execution`), has the arm carry the blocks in one goal of the world's
``place_blocks`` action, with feedback block by block, and publishes the ``ExecutionReport``
(latched) as its result too. A cancel takes effect after the current block. A goal for a
revision never received, or for a model with no tree or an open question, is aborted with the
reason. Ids are ``exec-<token>-<n>``; the world is asked as ``requester="executor"`` with the
execution id as ``request_id`` (retried while it is away or busy).

What it keeps (bounded) and how a restart takes it up is :mod:`pbd_sim.execution_record`'s
(``executor.json`` of the session); verdicts (``/pbd/judge``) follow :mod:`pbd_sim.judging`:
one taken is republished on ``judgments``, its corrections on ``demonstrations``.

It talks to itself over the graph, by design. With ``auto_execute`` each new model is executed
by a goal sent to its own action server: so every execution, its own or one ``pbd execute``
asks for, is a goal of one server, run one at a time, with feedback on the action's topic (the
console's progress line) and a status, canceled by ``pbd cancel`` or the console's Stop. A
verdict published on ``judgments`` by anyone (any QoS) is taken as a ``judge`` call; its own
come back there too (rclpy cannot ignore a node's own publications) and
:func:`pbd_sim.judging.judge` answers them "same verdict, nothing changed". Parameters:
:data:`PARAMETERS`.
"""
from __future__ import annotations

import collections
import queue
import sys
import threading

from action_msgs.msg import GoalStatus
import rclpy
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Header

from pbd_learner.wording import count
from pbd_msgs.action import ExecuteModel, PlaceBlocks
from pbd_msgs.msg import (Demonstration, ExecutedPlacement, ExecutionReport, Judgment,
                          Placement, TaskModel)
from pbd_msgs.srv import Judge, ResetScene
from pbd_tools import graph
from pbd_tools.action_client import ActionClient
from pbd_tools.health import ERROR, Health, OK, WARN
from pbd_tools.message_data import message_to_ordereddict, set_message_fields
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.protocol import call, ProtocolError, run_goal
from pbd_tools.qos import profile, subscribe_latched
from pbd_tools.session_folders import state_file, StateFile
from pbd_tools.spin import quiet_at_shutdown, RESULT_KEPT, spin_node

from .execution_msgs import (correction_msg, executed_placement, judgment_msg, key_of,
                             tree_score, verdict_from_msg)
from .saved_state import refused_foreign, session_param
from .scene_msgs import scene_from_msg
from ..execution import DONE, outcome_message, plan_execution, PlanProgress
from ..execution_record import ExecutionRecord, ReceivedModels
from ..judging import judge
from ..scene_ids import run_token

PARAMETERS = (
    Param("seed", 1000, "refreshed scene k is sampled from seed + k", read_only=True,
          minimum=0),
    Param("use_arm", True, "pick and place with the arm", read_only=True),
    Param("threshold", 0.5, "a place is positive when its score is above this", read_only=True,
          minimum=0.0, check=lambda t: None if t < 1.0 else "threshold must be below 1"),
    Param("step_timeout", 120.0, "bound in seconds on each wait for the world", read_only=True,
          check=lambda t: None if t > 0 else "step_timeout must be positive"),
    Param("auto_execute", True, "execute every new model as it arrives (false: only on "
          "request)", read_only=True),
    session_param("executor"),
    Param("models_kept", 32, "model revisions kept for execute_model goals to name",
          read_only=True, minimum=1),
    Param("executions_kept", 64, "executions kept for verdicts to name (an older one is "
          "refused as unknown)", read_only=True, minimum=1),
)


class ExecutorNode(Node):
    """The executor (module docstring): ROS plumbing over its record and the judging rules."""

    def __init__(self, **kwargs):
        super().__init__("executor", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        group = ReentrantCallbackGroup()
        self.reset = self.create_client(ResetScene, graph.WORLD_RESET.name, callback_group=group)
        self.place_blocks = ActionClient(self, PlaceBlocks, graph.PLACE_BLOCKS.name,
                                         callback_group=group)
        self.report_pub = self.create_publisher(ExecutionReport, graph.EXECUTIONS.name,
                                                profile(graph.EXECUTIONS))
        self.judgment_pub = self.create_publisher(Judgment, graph.JUDGMENTS.name,
                                                  profile(graph.JUDGMENTS))
        self.correction_pub = self.create_publisher(Demonstration, graph.DEMONSTRATIONS.name,
                                                    profile(graph.DEMONSTRATIONS))
        self.health = Health(self)
        self.create_service(Judge, graph.JUDGE.name, self._judge, callback_group=group)
        # someone else's verdicts (any QoS), and our own heard back (module docstring)
        subscribe_latched(self, Judgment, graph.JUDGMENTS, self._on_judgment,
                          callback_group=group)
        self.create_subscription(TaskModel, graph.MODEL.name, self._on_model, profile(graph.MODEL),
                                 callback_group=group)
        self.models = ReceivedModels(self.p["models_kept"])
        self.state = StateFile(state_file(self.p["session"], "executor.json"))
        self.record = ExecutionRecord(run_token(), self.p["executions_kept"],
                                      self.p["models_kept"], save=self.state.save)
        self._restore()
        self.goals = threading.Lock()
        # the goal executing now, and its place_blocks goal (to pass a cancel on)
        self.running = self.world_goal = None
        self.waiting: collections.deque = collections.deque()
        self.server = ActionServer(self, ExecuteModel, graph.EXECUTE_MODEL.name,
                                   quiet_at_shutdown(ExecuteModel, self._serve),
                                   callback_group=group, handle_accepted_callback=self._queue,
                                   cancel_callback=self._on_cancel, result_timeout=RESULT_KEPT)
        self.own_goals = ActionClient(self, ExecuteModel, graph.EXECUTE_MODEL.name,
                                      callback_group=group)
        self.todo: queue.Queue = queue.Queue()
        self.worker = threading.Thread(target=self._work, daemon=True)
        self.worker.start()

    def _restore(self) -> None:
        """Take up the executions of the process before (with ``session``)."""
        document = self.state.load()
        if not document:
            return
        interrupted = self.record.restore(document, source=str(self.state.path))
        if interrupted:
            self.health.report(WARN, interrupted[0], f"{interrupted[0]} (model {interrupted[1]})"
                               f" was interrupted by a restart of the executor: it is never "
                               f"judged, and the model is executed again")
        if self.record.last_report:
            self.report_pub.publish(set_message_fields(ExecutionReport(), self.record.last_report))
        self.get_logger().info(
            f"restored {count(len(self.record.executions), 'execution')} and "
            f"{count(len(self.record.taken), 'executed model')} from {self.state.path}")

    def _foreign(self, named: str, what: str) -> bool:
        """Report (WARN) and return True when a message names another teaching session."""
        return refused_foreign(self.health, self.p["session"], named, what)

    def _on_judgment(self, msg: Judgment) -> None:
        if not self._foreign(msg.session_id, f"judgment of {msg.execution_id[:40]}"):
            self._judge(msg, Judge.Response())

    def _on_model(self, model: TaskModel) -> None:
        if self._foreign(model.session_id, f"model {model.revision}"):
            return      # another graph's learner, in this namespace: never executed
        self.models.add(model)
        if not self.p["auto_execute"]:
            why = "received (auto_execute is off: an execute_model goal executes it)"
        elif model.open_question_id:   # the robot asks before it acts
            why = f"waits for the answer to {model.open_question_id}"
        elif not model.tree:
            return
        elif not self.record.take_model(key_of(model)):   # a restarted learner's, again
            why = "was executed before: not executed again"
        else:
            self.todo.put(model)
            return
        self.get_logger().info(f"model {model.revision} {why}")

    def _work(self) -> None:
        """Execute the queued new models one by one, each as a goal sent to ourselves."""
        while rclpy.ok():
            model = self.todo.get()
            if model is None:
                return
            try:
                run_goal(self.own_goals, graph.EXECUTE_MODEL.name,
                         ExecuteModel.Goal(revision=model.revision),
                         f"execute model {model.revision}", self.p["step_timeout"] * 10,
                         resend=False)   # no request id: a goal sent twice runs twice
            except ProtocolError as err:
                self._failed(model.revision, err)

    def _failed(self, revision: int, err) -> None:
        self.health.report(ERROR, str(revision), f"execution of model {revision} failed: {err}")

    def _queue(self, goal_handle) -> None:
        """Start an accepted goal, or keep it until the running one ends (one at a time)."""
        with self.goals:
            if self.running is None:
                self.running = goal_handle
                goal_handle.execute()
            else:
                self.waiting.append(goal_handle)

    def _on_cancel(self, goal_handle) -> CancelResponse:
        """Accept a cancel; the running goal's is passed on to its world goal at once."""
        with self.goals:
            world_goal = self.world_goal if goal_handle is self.running else None
        if world_goal is not None:
            world_goal.cancel_goal_async()   # the world stops between moves
        return CancelResponse.ACCEPT

    def _next(self) -> None:
        with self.goals:
            self.running = self.waiting.popleft() if self.waiting else None
            if self.running is not None:
                self.running.execute()

    def _serve(self, goal_handle) -> ExecuteModel.Result:
        """Run one ``execute_model`` goal to its end (canceled, aborted or succeeded)."""
        revision = goal_handle.request.revision
        try:
            model, refusal = self.models.to_execute(revision)
            if goal_handle.is_cancel_requested:   # while it waited for its turn
                return _ended(goal_handle.canceled, revision,
                              "canceled before it began; nothing moved")
            if refusal:
                self.get_logger().warning(f"execute_model refused: {refusal}")
                return _ended(goal_handle.abort, revision, refusal)
            execution_id, number = self.record.begin(model.revision)
            try:
                report, canceled = self._execute(execution_id, self.p["seed"] + number,
                                                 model, goal_handle)
            except (ProtocolError, ValueError) as err:
                self.record.abandon()   # failed, reported as such: not an interruption
                self._failed(model.revision, err)
                return _ended(goal_handle.abort, model.revision, f"execution failed: {err}")
            (goal_handle.canceled if canceled else goal_handle.succeed)()
            return ExecuteModel.Result(report=report)
        finally:
            self._next()

    def _carry_out(self, plan, execution_id: str, scene_id: str, revision: int, poses,
                   goal_handle) -> tuple[list[ExecutedPlacement], bool]:
        """
        Carry out ``plan`` with one world ``place_blocks`` goal: (placements, canceled).

        Feedback comes block by block as the world reports each move (:class:`PlanProgress`);
        a cancel of ``goal_handle`` reaches the world's goal (:meth:`_on_cancel`), which
        stops between moves.
        """
        placements: list[ExecutedPlacement] = []

        def report(i: int, phase: str, outcome) -> None:
            d = plan[i]
            step = {"execution_id": execution_id, "scene_id": scene_id, "phase": phase,
                    "model_revision": revision, "index": i + 1, "total": len(plan),
                    "block_id": d.block_id, "place_id": d.place_id or ""}
            if phase == DONE:   # with what happened, and where the block came to rest
                placements.append(executed_placement(d, outcome))
                step.update(placement=placements[-1], final_pose=(
                    outcome.placement.final_pose if outcome is not None
                    and outcome.placement.block_id else poses[d.block_id]))
            goal_handle.publish_feedback(ExecuteModel.Feedback(**step))

        def accepted(handle) -> None:
            with self.goals:
                self.world_goal = handle
            if goal_handle.is_cancel_requested:   # it came before the world took the goal
                handle.cancel_goal_async()

        progress = PlanProgress(plan, report)
        moves = [plan[i] for i in progress.moves]
        status = GoalStatus.STATUS_SUCCEEDED
        if moves and not goal_handle.is_cancel_requested:
            try:
                status, result = run_goal(
                    self.place_blocks, graph.PLACE_BLOCKS.name, PlaceBlocks.Goal(
                        block_ids=[d.block_id for d in moves],
                        place_ids=[d.place_id for d in moves],
                        placed_by=Placement.PLACED_BY_ROBOT, use_arm=self.p["use_arm"],
                        request_id=execution_id, scene_id=scene_id),
                    "place the blocks", self.p["step_timeout"] * len(moves),
                    feedback=lambda f: progress.moved(f.index, f.phase, f.outcome),
                    node=self, accepted=accepted)
            finally:
                with self.goals:
                    self.world_goal = None
            if status not in (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED,
                              GoalStatus.STATUS_CANCELED):
                raise ProtocolError(f"place the blocks: the world ended the goal with status "
                                    f"{status}: {result.message}")
            if len(result.moves) < len(moves) and status != GoalStatus.STATUS_CANCELED:
                raise ProtocolError(f"place the blocks: the world made {len(result.moves)} "
                                    f"of {len(moves)} moves: {result.message}")
            progress.ended(result.moves)   # the result is what counts: feedback is not waited for
        canceled = status == GoalStatus.STATUS_CANCELED or goal_handle.is_cancel_requested
        if plan and not canceled:
            progress.finish()   # the blocks after the last move, which stay
        return placements, canceled and len(placements) < len(plan)

    def _execute(self, execution_id: str, seed: int, model: TaskModel, goal_handle
                 ) -> tuple[ExecutionReport, bool]:
        """Execute ``model`` for ``goal_handle`` and publish the report: (report, canceled)."""
        # Retried while the world is away or busy (a demonstration in progress): the
        # world answers a repeated request id once.
        reset = call(self.reset, ResetScene.Request(seed=seed, requester="executor",
                                                    request_id=execution_id),
                     "refresh the scene", self.p["step_timeout"], node=self)
        if not reset.success:
            raise ProtocolError(f"refresh refused: {reset.message}")
        scene = scene_from_msg(reset.scene)
        poses = {b.id: b.pose for b in reset.scene.blocks}
        plan = plan_execution(scene, tree_score(model), self.p["threshold"])
        placements, canceled = self._carry_out(plan, execution_id, scene.scene_id,
                                               model.revision, poses, goal_handle)
        moved = sum(p.moved for p in placements)
        report = ExecutionReport(
            header=Header(stamp=self.get_clock().now().to_msg()), execution_id=execution_id,
            scene_id=scene.scene_id, model_revision=model.revision, placements=placements,
            success=moved == len(plan), session_id=self.p["session"],
            message=outcome_message(plan, moved, [p.block_id for p in placements],
                                    [p.error for p in placements if p.error], canceled))
        self.record.finish(execution_id, model.revision, key_of(model), scene,
                           {p.block_id: (p.place_id if p.moved else None) for p in placements},
                           message_to_ordereddict(report))
        self.report_pub.publish(report)
        self.get_logger().info(f"{execution_id} (model {model.revision}, scene {scene.scene_id}): "
                               f"{report.message}")
        return report, canceled

    def _judge(self, request, response):
        """Take the verdict of ``request`` (a Judge request or a Judgment) by the rules."""
        stamp = self.get_clock().now().to_msg()
        judged = judge(self.record, verdict_from_msg(request, stamp))
        response.accepted, response.message = judged.accepted, judged.message
        if not judged.accepted:
            self.health.report(WARN, request.execution_id or "judge",
                               f"judgment refused: {judged.message}")
            return response
        if not judged.changed:
            return response   # a retry, or our own verdict heard back: nothing changed
        self.judgment_pub.publish(judgment_msg(judged.verdict, self.p["session"]))
        if judged.correction is not None:
            self.correction_pub.publish(correction_msg(judged.correction, stamp,
                                                       self.p["session"]))
        self.health.report(OK, request.execution_id,
                           judged.message + (f": {request.comment}" if request.comment else ""))
        return response

    def close(self) -> None:
        """Stop the worker and the action servers and clients."""
        self.todo.put(None)   # ends the worker thread
        self.server.destroy()
        self.own_goals.destroy()
        self.place_blocks.destroy()


def _ended(end, revision: int, message: str) -> ExecuteModel.Result:
    """End a goal that moved nothing by ``end`` (its handle's abort or canceled)."""
    end()
    return ExecuteModel.Result(report=ExecutionReport(model_revision=revision, success=False,
                                                      message=message))


def main(args=None) -> int:
    # One thread runs the goal (it waits on the world), the others take the world's
    # answers, cancel requests, models and judgments meanwhile.
    return spin_node(ExecutorNode, args, threads=4, refused=(ValueError,))


if __name__ == "__main__":
    sys.exit(main())
