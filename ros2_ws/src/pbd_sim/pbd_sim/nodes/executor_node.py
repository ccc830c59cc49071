"""
The executor node: the robot carries out each new task model, and takes the verdict.

Every execution is a goal of its ``execute_model`` action (docs/graph.md#actions): it refreshes
the world with a new scene, decides a place per block from the model's tree
(:mod:`pbd_sim.execution`), has the arm carry the blocks in one goal of the world's
``place_blocks`` action, with feedback block by block, and publishes the ``ExecutionReport``
(latched) as its result too. A cancel takes effect after the current block. A goal for a
revision never received, for a model with no tree or an open question, or of another
``session_id`` (at once, not queued) is aborted with the reason. Ids are ``exec-<token>-<n>``;
the world is asked as ``requester="executor"`` with the execution id as ``request_id``
(retried while it is away or busy). Its own goals and world calls name its ``session``.

What it keeps (bounded) and how a restart takes it up is :mod:`pbd_sim.execution_record`'s
(``executor.json`` of the session); verdicts (``/pbd/judge``): :mod:`.executor_verdicts`.
With ``source:=camera`` it plans from the perception node's first frame of the refreshed
scene, the arm picks at the poses seen, and the report puts where the camera sees each
block after it next to the world's truth (:mod:`pbd_sim.seen_execution`, :mod:`.camera_view`).

It talks to itself over the graph, by design. With ``auto_execute`` each new model is executed
by a goal sent to its own action server: so every execution, its own or one ``pbd execute``
asks for, is a goal of one server, run one at a time, with feedback on the action's topic (the
console's progress line) and a status, canceled by ``pbd cancel`` or the console's Stop. A
verdict published on ``judgments`` by anyone (any QoS) is taken as a ``judge`` call; its own
come back there too (rclpy cannot ignore a node's own publications), and
:func:`pbd_sim.judging.judge` answers them "same verdict". Parameters: :data:`PARAMETERS`.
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
from pbd_tools.health import ERROR, Health, refused_request, WARN
from pbd_tools.message_data import message_to_ordereddict, set_message_fields
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.protocol import call, ProtocolError, run_goal
from pbd_tools.qos import profile, subscribe_latched
from pbd_tools.session_folders import request_refusal, state_file, StateFile
from pbd_tools.spin import quiet_at_shutdown, RESULT_KEPT, spin_node

from .camera_view import CameraView
from .execution_msgs import (add_beliefs, check_world_result, ended, executed_placement, key_of,
                             move_poses, tree_score, world_truth)
from .executor_verdicts import Verdicts
from .saved_state import session_param
from .scene_msgs import scene_from_msg
from ..execution import DONE, outcome_message, plan_execution, PlanProgress
from ..execution_record import ExecutionRecord, ReceivedModels
from ..perception.seen_demonstration import sensor_readings
from ..scene_ids import run_token
from ..seen_execution import plan_from_view, SOURCES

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
    Param("source", "truth", "plan from the world's scene (truth) or from what the camera "
          "sees (camera: the perception node's detections)", read_only=True, choices=SOURCES),
)


class ExecutorNode(Verdicts, Node):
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
        self.camera = CameraView(self, group) if self.p["source"] == "camera" else None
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
                         ExecuteModel.Goal(revision=model.revision,
                                           session_id=self.p["session"]),
                         f"execute model {model.revision}", self.p["step_timeout"] * 10,
                         resend=False)   # no request id: a goal sent twice runs twice
            except ProtocolError as err:
                self._failed(model.revision, err)

    def _failed(self, revision: int, err) -> None:   # noqa: D102 (one line says it)
        self.health.report(ERROR, str(revision), f"execution of model {revision} failed: {err}")

    def _queue(self, goal_handle) -> None:
        """Start an accepted goal, or keep it until the running one ends (one at a time)."""
        if request_refusal(self.p["session"], goal_handle.request.session_id, ""):
            goal_handle.execute()   # refused at once (_serve), not queued behind another
            return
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
        if why := refused_request(self.health, self.p["session"], goal_handle.request,
                                  "execute_model goal"):
            return ended(goal_handle.abort, revision, why)   # never queued (_queue)
        try:
            model, refusal = self.models.to_execute(revision)
            if goal_handle.is_cancel_requested:   # while it waited for its turn
                return ended(goal_handle.canceled, revision,
                             "canceled before it began; nothing moved")
            if refusal:
                self.get_logger().warning(f"execute_model refused: {refusal}")
                return ended(goal_handle.abort, revision, refusal)
            execution_id, number = self.record.begin(model.revision)
            try:
                report, canceled = self._execute(execution_id, self.p["seed"] + number,
                                                 model, goal_handle)
            except (ProtocolError, ValueError) as err:
                self.record.abandon()   # failed, reported as such: not an interruption
                self._failed(model.revision, err)
                return ended(goal_handle.abort, model.revision, f"execution failed: {err}")
            (goal_handle.canceled if canceled else goal_handle.succeed)()
            return ExecuteModel.Result(report=report)
        finally:
            self._next()

    def _carry_out(self, plan, execution_id: str, scene_id: str, revision: int, poses,
                   goal_handle, moves_at) -> tuple[list[ExecutedPlacement], bool, list]:
        """
        Carry out ``plan`` in one world ``place_blocks`` goal: (placements, canceled, outcomes).

        Feedback block by block (:class:`PlanProgress`); a cancel reaches the world's goal
        (:meth:`_on_cancel`), which stops between moves. ``moves_at``: block id -> its pick
        and release points (the camera's), or empty (the world picks each where it stands).
        """
        placements, outcomes = [], []   # ExecutedPlacements; the world's MoveOutcomes

        def report(i: int, phase: str, outcome) -> None:
            d = plan[i]
            step = {"execution_id": execution_id, "scene_id": scene_id, "phase": phase,
                    "model_revision": revision, "index": i + 1, "total": len(plan),
                    "block_id": d.block_id, "place_id": d.place_id or ""}
            if phase == DONE:   # with what happened, and where the block came to rest
                placements.append(executed_placement(d, outcome))
                outcomes.extend([outcome] if outcome is not None else [])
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
            picks, places = move_poses(moves_at, [d.block_id for d in moves])
            try:
                status, result = run_goal(
                    self.place_blocks, graph.PLACE_BLOCKS.name, PlaceBlocks.Goal(
                        block_ids=[d.block_id for d in moves],
                        place_ids=[d.place_id for d in moves], pick_poses=picks,
                        placed_by=Placement.PLACED_BY_ROBOT, use_arm=self.p["use_arm"],
                        request_id=execution_id, scene_id=scene_id, place_poses=places,
                        session_id=self.p["session"]),
                    "place the blocks", self.p["step_timeout"] * len(moves),
                    feedback=lambda f: progress.moved(f.index, f.phase, f.outcome),
                    node=self, accepted=accepted)
            finally:
                with self.goals:
                    self.world_goal = None
            check_world_result(status, result, len(moves))
            progress.ended(result.moves)   # the result is what counts: feedback is not waited for
        canceled = status == GoalStatus.STATUS_CANCELED or goal_handle.is_cancel_requested
        if plan and not canceled:
            progress.finish()   # the blocks after the last move, which stay
        return placements, canceled and len(placements) < len(plan), outcomes

    def _execute(self, execution_id: str, seed: int, model: TaskModel, goal_handle
                 ) -> tuple[ExecutionReport, bool]:
        """Execute ``model`` for ``goal_handle`` and publish the report: (report, canceled)."""
        # retried while the world is away or busy: it answers a repeated request id once
        reset = call(self.reset, ResetScene.Request(seed=seed, requester="executor",
                                                    request_id=execution_id,
                                                    session_id=self.p["session"]),
                     "refresh the scene", self.p["step_timeout"], node=self)
        if not reset.success:
            raise ProtocolError(f"refresh refused: {reset.message}")
        scene = scene_from_msg(reset.scene)
        poses = {b.id: b.pose for b in reset.scene.blocks}
        moves_at, view = {}, None
        if self.camera is None:
            plan = plan_execution(scene, tree_score(model), self.p["threshold"])
        else:   # the scene's sensors (ids, f1..f10) and the camera: no true pose, no look
            view = self.camera.look(reset.scene.header.stamp, sensor_readings(scene),
                                    self.p["step_timeout"], "the refreshed scene")
            plan, moves_at = plan_from_view(view[1], sensor_readings(scene),
                                            tree_score(model), self.p["threshold"])
        placements, canceled, outcomes = self._carry_out(
            plan, execution_id, scene.scene_id, model.revision, poses, goal_handle, moves_at)
        truth, beliefs = world_truth(reset.scene, outcomes), None
        if view is not None and not canceled:   # the camera's frame after the last move
            beliefs = self.camera.believe(view[0], (outcomes[-1].placement if outcomes else
                                                    reset.scene).header.stamp,
                                          truth, self.p["step_timeout"])
        moved = sum(p.moved for p in placements)
        report = ExecutionReport(
            header=Header(stamp=self.get_clock().now().to_msg()), execution_id=execution_id,
            scene_id=scene.scene_id, model_revision=model.revision, placements=placements,
            success=moved == len(plan), session_id=self.p["session"],
            source=self.p["source"], disagreements=add_beliefs(placements, truth, beliefs),
            message=outcome_message(plan, moved, [p.block_id for p in placements],
                                    [p.error for p in placements if p.error], canceled))
        self.record.finish(execution_id, model.revision, key_of(model), scene,
                           {p.block_id: (p.place_id if p.moved else None) for p in placements},
                           message_to_ordereddict(report))
        self.report_pub.publish(report)
        self.get_logger().info(f"{execution_id} (model {model.revision}, scene {scene.scene_id}): "
                               f"{report.message}")
        return report, canceled

    def close(self) -> None:
        """Stop the worker and the action servers and clients."""
        self.todo.put(None)   # ends the worker thread
        self.server.destroy()
        self.own_goals.destroy()
        self.place_blocks.destroy()


def main(args=None) -> int:
    # One thread runs the goal (it waits on the world), the others take the world's
    # answers, cancel requests, models and judgments meanwhile.
    return spin_node(ExecutorNode, args, threads=4, refused=(ValueError,))


if __name__ == "__main__":
    sys.exit(main())
