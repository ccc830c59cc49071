"""
The executor node: the robot carries out each new task model, and takes the verdict.

Every execution is a goal of its ``execute_model`` action (``/pbd/execute_model``): it
refreshes the world with a new scene (the paper's step 3), decides a place for every
block from the model's decision tree (the rule of :mod:`pbd_sim.execution`: the most
confident positive place; none -> the block stays), has the arm carry the blocks with
one goal of the world's ``place_blocks`` action (the whole plan in one exchange), and
publishes the ``ExecutionReport`` (latched) as
well as returning it as the goal's result. Feedback comes block by block: block i of n,
the block, its place and the arm's phase, then ``done`` with what happened and where the
block came to rest. A cancel takes effect after the current block: the blocks done so
far stay where the feedback said, the others are left where they stand, and the report
("canceled after 2/5 blocks") is published and can be judged like any other.

The goal names a model revision (0: the newest); a revision never received, or a model
with no tree or with an open question, is refused: the goal is aborted with the reason as
the report's message, and nothing moves. Goals run one at a time, in order. With
``auto_execute`` (the default) every new model is executed as it arrives, by a goal the
executor sends itself, so its progress is seen and stopped like any other (``pbd
execute`` and ``pbd cancel``, the console's Stop).

Execution ids are ``exec-<token>-<n>``: a token of six random characters drawn when the
process starts (as the world's scene ids, :mod:`pbd_sim.scene_ids`) and the execution's
number, so a restarted executor never reuses an id. The refresh asks the world as
``requester="executor"`` with the execution id as its ``request_id``, and the
``place_blocks`` goal names the execution's scene and the execution id too; every call
is retried with backoff while the world is away or refuses with ``busy`` (a person's
demonstration in progress: the executor waits for its finish, up to ``step_timeout``).

With ``session`` set the executor keeps ``executor.json`` in the session's folder
(:mod:`pbd_tools.session_folders`): the models executed, each execution (its model, scene, the
robot's placements and its verdict) and the one running. A restarted executor does not
execute a model it executed before, takes verdicts for the executions of the process
before, and republishes the last report (latched). An execution it was running when it
was killed is *interrupted*: it never had a report, it is reported on ``status`` (WARN)
and any verdict for it is refused ("interrupted ... cannot be judged"); its model is
executed again, from a fresh scene, under a new id, when the model arrives (latched),
and that execution is judged as usual. So every execution with a report is judged at
most once, and none is left in between.

What it keeps is bounded, so a session of any length runs in the same memory and the same
executor.json: the newest ``models_kept`` model revisions (a goal naming an older one is
refused: "no model with revision 3 ... (the executor keeps the 32 newest)"), the keys of
the newest ``models_kept`` models executed (what a restarted learner may republish), and
the newest ``executions_kept`` executions (a verdict for an older one is refused as
unknown, and says that only the newest are kept).

It serves ``judge`` (``/pbd/judge``): the instructor's
verdict for an execution id, accepted once per execution and republished on
``judgments``; an unknown id is refused with the reason. The same verdict again (a
retry) is accepted ("already judged ...: same verdict") and changes nothing; a different
verdict for a judged execution is refused. A verdict
published on ``judgments`` by someone else (``ros2 topic pub``, latched or default QoS)
is taken the same way, once per execution id; a refusal of one is reported. A wrong
verdict may carry *corrections*, where misplaced blocks belong (``pbd judge exec-3 --wrong
--correct b2=p1``, or dragging the block in the console): each names a block and a place
of that execution's scene other than the robot's choice, and they are published on
``demonstrations`` as a partial demonstration ``correction-<execution id>`` (the right
place a positive instance, the robot's a negative), which the learner learns from. A
correction of a block or place not in the execution, to where the robot put it, or with a
correct verdict is refused, and the verdict with it (nothing changes).

With the learner's ``ask_features`` the robot asks before it acts: a model whose
``open_question_id`` is set is not executed (the log says "model 3 waits for the answer
to question-001"); the model the learner publishes after the answer is. A person answers
with ``pbd answer question-001 --yes`` (or ``--no``), the scripted instructor with
``answer_questions:=true``; turning ``ask_features`` off withdraws the question and the
learner republishes the model with none open, which is then executed. So each
demonstration gives one execution, of the final model for it, and no two executions
ever share the world. Each model is executed once: a model with the same strategy, last
demonstration, subset and alternatives as one executed before (a restarted learner
republishing it) is skipped.

Parameters
----------
seed : int, default 1000       refreshed scene k is sampled from seed + k
use_arm : bool, default True   pick and place with the Panda (False: move blocks directly)
threshold : float, default 0.5 a place is positive when its score is above this
step_timeout : float, default 120.0  bound (s) on each wait for the world
auto_execute : bool, default True  execute every new model (False: only on request)
session : str, default ""      keep executor.json in this session's folder ("": memory only)
models_kept : int, default 32  model revisions kept for goals to name (older: refused)
executions_kept : int, default 64  executions kept for verdicts (older: refused as unknown)

"""
from __future__ import annotations

import collections
import hashlib
import json
import queue
import sys
import threading

from action_msgs.msg import GoalStatus
import rclpy
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Header

from pbd_learner.id3 import DecisionTree
from pbd_learner.wording import count, known
from pbd_msgs.action import ExecuteModel, PlaceBlocks
from pbd_msgs.msg import (Demonstration, ExecutedPlacement, ExecutionReport, Instance, Judgment,
                          Placement, TaskModel)
from pbd_msgs.srv import Judge, ResetScene
from pbd_tools import graph
from pbd_tools.action_client import ActionClient
from pbd_tools.bounded import keep_newest
from pbd_tools.health import ERROR, Health, OK, WARN
from pbd_tools.message_data import message_to_ordereddict, set_message_fields
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.protocol import call, ProtocolError, run_goal
from pbd_tools.qos import profile, subscribe_latched
from pbd_tools.session_folders import state_file, StateFile
from pbd_tools.spin import spin_node

from .scene_msgs import scene_from_msg
from ..execution import plan_execution
from ..matching_task import (ATTRIBUTES, correction_id, correction_record, FEATURE_NAMES,
                             Scene)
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
    Param("session", "", "teaching session whose executor.json keeps the executions "
          "('': memory only)", read_only=True),
    Param("models_kept", 32, "model revisions kept for execute_model goals to name",
          read_only=True, minimum=1),
    Param("executions_kept", 64, "executions kept for verdicts to name (an older one is "
          "refused as unknown)", read_only=True, minimum=1),
)
DONE = "done"   # the feedback phase of a finished block


def model_key(model: TaskModel) -> str:
    """
    Return what tells two models apart for execution, as a digest (kept in executor.json).

    The strategy, last demonstration, subset and alternatives: a restarted learner
    republishing a model it published before gives the same key, and it is not executed
    again. A SHA-256 digest of them, not the text: ``exact``'s alternatives run to
    kilobytes a model, and executor.json is written on every execution.
    """
    return hashlib.sha256(json.dumps(
        [model.strategy, model.last_demonstration_id, list(model.subset),
         [list(a.features) for a in model.alternatives]]).encode()).hexdigest()


class Interrupted:
    """An execution that a restart of the executor cut off: never judged (see the module)."""

    def __init__(self, revision: int):
        self.revision = revision


def tree_score(model: TaskModel):
    """``score(block, place)`` of a TaskModel: the positive fraction of the reached node."""
    tree = DecisionTree.from_nodes(model.tree, FEATURE_NAMES)

    def score(block, place) -> float:
        row = [block.attributes[a] for a in ATTRIBUTES] + [place.attributes[a] for a in ATTRIBUTES]
        return float(tree.predict_proba_values([row])[0])
    return score


class ExecutorNode(Node):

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
        subscribe_latched(self, Judgment, graph.JUDGMENTS, self._on_judgment, callback_group=group)
        self.create_subscription(TaskModel, graph.MODEL.name, self._on_model, profile(graph.MODEL),
                                 callback_group=group)
        self.lock = threading.Lock()
        # Each of these keeps its newest entries only (insertion order; see _forget).
        # execution id -> its verdict (None: not judged yet; Interrupted: never judged)
        self.executions: dict[str, Judgment | Interrupted | None] = {}
        self.executed_in: dict[str, tuple] = {}   # execution id -> (scene, block -> robot's place)
        self.executed: dict[str, None] = {}       # model_key of the models queued or done
        self.models: dict[int, TaskModel] = {}   # revision -> the newest model with it
        self.newest: TaskModel | None = None
        self.token = run_token()   # execution ids exec-<token>-<n>: unique across restarts
        self.count = 0
        self.state = StateFile(state_file(self.p["session"], "executor.json"))
        self.saved = {"finished": [], "executions": {}, "running": None, "count": 0,
                      "last_report": None}
        self._restore()
        self.goals = threading.Lock()
        self.running = None                  # the goal executing now
        self.world_goal = None               # its place_blocks goal (to pass a cancel on)
        self.waiting: collections.deque = collections.deque()
        self.server = ActionServer(self, ExecuteModel, graph.EXECUTE_MODEL.name, self._serve,
                                   callback_group=group, handle_accepted_callback=self._queue,
                                   cancel_callback=self._on_cancel)
        self.own_goals = ActionClient(self, ExecuteModel, graph.EXECUTE_MODEL.name,
                                      callback_group=group)
        self.todo: queue.Queue = queue.Queue()
        self.worker = threading.Thread(target=self._work, daemon=True)
        self.worker.start()

    # --------------------------------------------------------------- execution
    def _on_model(self, model: TaskModel) -> None:
        with self.lock:
            self.models.pop(model.revision, None)   # a revision received again is the newest
            self.models[model.revision] = self.newest = model
            keep_newest(self.models, self.p["models_kept"])
        if not self.p["auto_execute"]:
            self.get_logger().info(f"model {model.revision} received (auto_execute is off: "
                                   f"an execute_model goal executes it)")
            return
        if model.open_question_id:   # the robot asks before it acts
            self.get_logger().info(f"model {model.revision} waits for the answer to "
                                   f"{model.open_question_id}")
            return
        # A restarted learner republishes the same model: execute each model once.
        key = model_key(model)
        with self.lock:
            if not model.tree:
                return
            if key in self.executed:
                self.get_logger().info(f"model {model.revision} was executed before: not "
                                       f"executed again")
                return
            self.executed[key] = None
            keep_newest(self.executed, self.p["models_kept"])
        self.todo.put(model)

    # ------------------------------------------------------------ durable state
    def _restore(self) -> None:
        """
        Take up the executions of the process before (with ``session``; see the module).

        The models it executed are not executed again; an execution it was running is
        interrupted (never judged), and its model is executed again when it arrives; its
        last report is published again (latched).
        """
        saved = self.state.load()
        if not saved:
            return
        self.saved.update(saved)
        self.count = int(self.saved["count"])
        self.executed.update(dict.fromkeys(self.saved["finished"]))
        for execution_id, entry in self.saved["executions"].items():
            verdict = entry.get("verdict")
            self.executions[execution_id] = (
                Interrupted(entry["revision"]) if entry.get("interrupted") else
                None if verdict is None else
                set_message_fields(Judgment(), verdict))
            if entry.get("scene"):
                self.executed_in[execution_id] = (Scene.from_dict(entry["scene"]),
                                                  entry["robot"])
        running, self.saved["running"] = self.saved["running"], None
        if running:
            execution_id = running["execution_id"]
            self.executions[execution_id] = Interrupted(running["revision"])
            self.saved["executions"][execution_id] = {"revision": running["revision"],
                                                      "interrupted": True}
            self.health.report(WARN, execution_id,
                               f"{execution_id} (model {running['revision']}) was interrupted "
                               f"by a restart of the executor: it is never judged, and the "
                               f"model is executed again")
        self._forget()   # a file of a version that kept everything, or of a larger bound
        self.state.save(self.saved)
        if self.saved["last_report"]:
            self.report_pub.publish(set_message_fields(ExecutionReport(),
                                                       self.saved["last_report"]))
        self.get_logger().info(f"restored {count(len(self.executions), 'execution')} and "
                               f"{count(len(self.executed), 'executed model')} from "
                               f"{self.state.path}")

    def _save_running(self, execution_id: str, model: TaskModel) -> None:
        with self.lock:
            self.saved["count"] = self.count
            self.saved["running"] = {"execution_id": execution_id, "revision": model.revision}
            self.state.save(self.saved)

    def _save_finished(self, model: TaskModel, report: ExecutionReport, scene, robot) -> None:
        """Record a finished execution (before its report is published: see the module)."""
        with self.lock:
            self.executions[report.execution_id] = None
            self.executed_in[report.execution_id] = (scene, robot)
            key = model_key(model)
            self.saved["finished"] = [k for k in self.saved["finished"] if k != key] + [key]
            self.saved["executions"][report.execution_id] = {
                "revision": model.revision, "scene": scene.to_dict(), "robot": robot,
                "verdict": None}
            self.saved["running"] = None
            self._forget()
            self.saved["last_report"] = json.loads(json.dumps(message_to_ordereddict(report)))
            self.state.save(self.saved)

    def _forget(self) -> None:
        """
        Keep the newest executions and executed models only (``*_kept``; with the lock).

        A verdict is for a recent execution, and a republished model is the learner's
        latest: what is older is forgotten, in memory and in executor.json alike.
        """
        keep_newest(self.executions, self.p["executions_kept"])
        for kept in (self.executed_in, self.saved["executions"]):
            for execution_id in [e for e in kept if e not in self.executions]:
                del kept[execution_id]
        del self.saved["finished"][:-self.p["models_kept"]]

    def _work(self) -> None:
        """Execute the queued new models one by one, each as a goal sent to ourselves."""
        while rclpy.ok():
            model = self.todo.get()
            if model is None:
                return
            try:
                run_goal(self.own_goals, graph.EXECUTE_MODEL.path,
                         ExecuteModel.Goal(revision=model.revision),
                         f"execute model {model.revision}", self.p["step_timeout"] * 10,
                         resend=False)   # no request id: a goal sent twice runs twice
            except ProtocolError as err:
                self._failed(model.revision, err)

    def _failed(self, revision: int, err) -> None:
        self.health.report(ERROR, str(revision), f"execution of model {revision} failed: {err}")

    # ------------------------------------------------------------ the action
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

    def _model_to_execute(self, revision: int) -> tuple[TaskModel | None, str]:
        """Find the model a goal asks for: (model, "") or (None, why there is none)."""
        with self.lock:
            model = self.newest if revision == 0 else self.models.get(revision)
            kept = sorted(self.models)
        if model is None:
            return None, (f"no model with revision {revision} (known: {known(kept)}; the "
                          f"executor keeps the {self.p['models_kept']} newest)" if revision
                          else "no model yet: demonstrate the task first")
        if not model.tree:
            return None, f"model {model.revision} has no decision tree yet"
        if model.open_question_id:
            return None, (f"model {model.revision} waits for the answer to "
                          f"{model.open_question_id}")
        return model, ""

    def _serve(self, goal_handle) -> ExecuteModel.Result:
        """Run one ``execute_model`` goal to its end (canceled, aborted or succeeded)."""
        revision = goal_handle.request.revision
        try:
            model, refusal = self._model_to_execute(revision)
            if goal_handle.is_cancel_requested:   # while it waited for its turn
                goal_handle.canceled()
                return ExecuteModel.Result(report=ExecutionReport(
                    model_revision=revision, success=False,
                    message="canceled before it began; nothing moved"))
            if refusal:
                self.get_logger().warning(f"execute_model refused: {refusal}")
                goal_handle.abort()
                return ExecuteModel.Result(report=ExecutionReport(
                    model_revision=revision, success=False, message=refusal))
            try:
                report, canceled = self._execute(model, goal_handle)
            except (ProtocolError, ValueError) as err:
                self._failed(model.revision, err)
                goal_handle.abort()
                return ExecuteModel.Result(report=ExecutionReport(
                    model_revision=model.revision, success=False,
                    message=f"execution failed: {err}"))
            if canceled:
                goal_handle.canceled()
            else:
                goal_handle.succeed()
            return ExecuteModel.Result(report=report)
        finally:
            self._next()

    def _carry_out(self, plan, execution_id: str, scene_id: str, revision: int, poses,
                   goal_handle) -> tuple[list[ExecutedPlacement], bool]:
        """
        Carry out ``plan`` with one world ``place_blocks`` goal: (placements, canceled).

        Feedback comes block by block as the world reports each move, a block the model
        sends nowhere is done at its turn; a cancel of ``goal_handle`` reaches the world's
        goal (:meth:`_on_cancel`), which stops between moves.
        """
        moves = [i for i, d in enumerate(plan) if d.place_id is not None]
        placements: list[ExecutedPlacement] = []
        lock = threading.Lock()   # feedback and the result may come on different threads

        def step(i: int) -> dict:
            d = plan[i]
            return {"execution_id": execution_id, "scene_id": scene_id,
                    "model_revision": revision, "index": i + 1, "total": len(plan),
                    "block_id": d.block_id, "place_id": d.place_id or ""}

        def done(upto: int, outcome=None) -> None:
            """Report plan[len(placements)..upto] done: blocks that stay, then ``outcome``'s."""
            while len(placements) <= upto:
                i = len(placements)
                d = plan[i]
                placed = ExecutedPlacement(
                    block_id=d.block_id, place_id=d.place_id or "",
                    confidence=float(d.score if d.score is not None else
                                     max(s for _, s in d.scores)),
                    decision=("no_place" if d.place_id is None else
                              "unique" if len(d.positives) == 1 else "most_confident"))
                pose = poses[d.block_id]
                if d.place_id is not None:
                    placed.moved = outcome.moved
                    placed.error = "" if outcome.success else outcome.message
                    if outcome.placement.block_id:
                        pose = outcome.placement.final_pose
                placements.append(placed)
                goal_handle.publish_feedback(ExecuteModel.Feedback(
                    **step(i), phase=DONE, placement=placed, final_pose=pose))

        def moves_done() -> int:
            return sum(p.place_id != "" for p in placements)

        def on_feedback(f) -> None:
            with lock:
                finished = moves_done()
                if f.index - 1 < finished:
                    return      # a resent goal answered again: reported already
                if f.phase != DONE:
                    goal_handle.publish_feedback(ExecuteModel.Feedback(
                        **step(moves[f.index - 1]), phase=f.phase))
                elif f.index - 1 == finished:
                    done(moves[f.index - 1], f.outcome)

        def accepted(handle) -> None:
            with self.goals:
                self.world_goal = handle
            if goal_handle.is_cancel_requested:   # it came before the world took the goal
                handle.cancel_goal_async()

        status = GoalStatus.STATUS_SUCCEEDED
        if moves and not goal_handle.is_cancel_requested:
            try:
                status, result = run_goal(
                    self.place_blocks, graph.PLACE_BLOCKS.path, PlaceBlocks.Goal(
                        block_ids=[plan[i].block_id for i in moves],
                        place_ids=[plan[i].place_id for i in moves],
                        placed_by=Placement.PLACED_BY_ROBOT, use_arm=self.p["use_arm"],
                        request_id=execution_id, scene_id=scene_id),
                    "place the blocks", self.p["step_timeout"] * len(moves),
                    feedback=on_feedback, node=self, accepted=accepted)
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
            with lock:   # the result is what counts: feedback is not waited for
                for j in range(moves_done(), len(result.moves)):
                    done(moves[j], result.moves[j])
        canceled = status == GoalStatus.STATUS_CANCELED or goal_handle.is_cancel_requested
        if plan and not canceled:
            done(len(plan) - 1)   # the blocks after the last move, which stay
        return placements, canceled and len(placements) < len(plan)

    def _execute(self, model: TaskModel, goal_handle) -> tuple[ExecutionReport, bool]:
        """Execute ``model`` for ``goal_handle`` and publish the report: (report, canceled)."""
        self.count += 1
        execution_id = f"exec-{self.token}-{self.count}"
        seed = self.p["seed"] + self.count
        self._save_running(execution_id, model)
        try:
            return self._execute_as(execution_id, seed, model, goal_handle)
        except (ProtocolError, ValueError):
            with self.lock:   # failed, reported as such: not an interruption
                self.saved["running"] = None
                self.state.save(self.saved)
            raise

    def _execute_as(self, execution_id: str, seed: int, model: TaskModel, goal_handle
                    ) -> tuple[ExecutionReport, bool]:
        timeout = self.p["step_timeout"]
        # Retried while the world is away or busy (a demonstration in progress): the
        # world answers a repeated request id once.
        reset = call(self.reset, ResetScene.Request(seed=seed, requester="executor",
                                                    request_id=execution_id),
                     "refresh the scene", timeout, node=self)
        if not reset.success:
            raise ProtocolError(f"refresh refused: {reset.message}")
        scene = scene_from_msg(reset.scene)
        poses = {b.id: b.pose for b in reset.scene.blocks}
        plan = plan_execution(scene, tree_score(model), self.p["threshold"])
        placements, canceled = self._carry_out(plan, execution_id, scene.scene_id,
                                               model.revision, poses, goal_handle)
        moved = sum(p.moved for p in placements)
        failed = [p.error for p in placements if p.error]
        handled = {p.block_id for p in placements}
        report = ExecutionReport(
            header=Header(stamp=self.get_clock().now().to_msg()), execution_id=execution_id,
            scene_id=scene.scene_id, model_revision=model.revision, placements=placements,
            success=moved == len(plan),
            message=((f"canceled after {len(placements)}/{len(plan)} blocks; " if canceled
                      else "")
                     + (f"{moved}/{len(placements)} blocks placed" if placements
                        else "nothing moved")
                     + (f"; failures: {'; '.join(failed)}" if failed else "")
                     + "".join(f"; {d.reason}" for d in plan
                               if d.place_id is None and d.block_id in handled)))
        self._save_finished(model, report, scene,
                            {p.block_id: (p.place_id if p.moved else None) for p in placements})
        self.report_pub.publish(report)
        self.get_logger().info(f"{execution_id} (model {model.revision}, scene {scene.scene_id}): "
                               f"{report.message}")
        return report, canceled

    # ---------------------------------------------------------------- judgment
    def _judge(self, request, response):
        with self.lock:
            judged = self.executions.get(request.execution_id)
            if isinstance(judged, Judgment) and _same_verdict(judged, request):
                # a retry (the instructor's, after a lost answer or its restart)
                response.accepted = True
                response.message = (f"execution {request.execution_id} was already judged "
                                    f"{'correct' if judged.correct else 'wrong'}: same verdict, "
                                    f"nothing changed")
                return response
            refusal = self._refusal(request)
            if refusal:
                response.accepted, response.message = False, refusal
                self.health.report(WARN, request.execution_id or "judge",
                                   f"judgment refused: {refusal}")
                return response
            verdict = Judgment(header=Header(stamp=self.get_clock().now().to_msg()),
                               execution_id=request.execution_id, correct=request.correct,
                               comment=request.comment, corrections=list(request.corrections))
            correction = self._correction(request)
            self.executions[request.execution_id] = verdict
            entry = self.saved["executions"].get(request.execution_id)
            if entry is not None:
                entry["verdict"] = json.loads(json.dumps(message_to_ordereddict(verdict)))
                self.state.save(self.saved)
        self.judgment_pub.publish(verdict)
        if correction is not None:
            self.correction_pub.publish(correction)
        response.accepted = True
        response.message = (f"execution {request.execution_id} judged "
                            f"{'correct' if request.correct else 'wrong'}"
                            + (f"; {count(len(request.corrections), 'correction')} sent as "
                               f"{correction.demonstration_id}" if correction else ""))
        self.health.report(OK, request.execution_id,
                           response.message + (f": {request.comment}" if request.comment else ""))
        return response

    def _on_judgment(self, msg: Judgment) -> None:
        """
        Take a verdict published on ``judgments`` as ``judge`` takes one.

        Someone else's (``ros2 topic pub``, any QoS); the executor's own verdicts come
        back here too and are skipped.
        """
        with self.lock:
            if self.executions.get(msg.execution_id) == msg:
                return   # the verdict this node published
        request = Judge.Request(execution_id=msg.execution_id, correct=msg.correct,
                                comment=msg.comment, corrections=list(msg.corrections))
        self._judge(request, Judge.Response())   # a refusal is reported there

    def _refusal(self, request) -> str:
        """Why a judgment is refused ("" when it is accepted)."""
        if request.execution_id not in self.executions:
            return (f"unknown execution id {request.execution_id!r} (known: "
                    f"{known(self.executions)}; the executor takes verdicts for its "
                    f"{self.p['executions_kept']} newest executions)")
        judged = self.executions[request.execution_id]
        if isinstance(judged, Interrupted):
            return (f"execution {request.execution_id} was interrupted by a restart of the "
                    f"executor and cannot be judged (model {judged.revision} is executed again "
                    f"under a new id)")
        if judged is not None:
            return (f"execution {request.execution_id} was already judged "
                    f"{'correct' if judged.correct else 'wrong'} (a different verdict is refused)")
        if request.corrections and request.correct:
            return "corrections come with a wrong verdict (the robot was right, you said)"
        blocks = [c.block_id for c in request.corrections]
        if len(set(blocks)) != len(blocks):
            return f"a block is corrected twice: {', '.join(blocks)}"
        try:
            self._correction(request)
        except ValueError as err:
            return f"correction refused: {err} (execution {request.execution_id})"
        return ""

    def _correction(self, request) -> Demonstration | None:
        """
        Return the correction as a partial demonstration (None without corrections).

        ValueError for a block or place not in the execution.
        """
        if not request.corrections:
            return None
        scene, robot = self.executed_in[request.execution_id]
        record = correction_record(
            scene, {c.block_id: (c.place_id, robot.get(c.block_id)) for c in request.corrections},
            correction_id(request.execution_id))
        return Demonstration(
            header=Header(stamp=self.get_clock().now().to_msg()),
            demonstration_id=record["demonstration_id"], scene_id=record["scene_id"],
            instructor="correction", feature_names=record["features"],
            instances=[Instance(block_id=b, place_id=q, values=v, label=y)
                       for b, q, v, y in zip(record["blocks"], record["places"],
                                             record["instances"], record["labels"])])

    def close(self) -> None:
        """Stop the worker and the action servers and clients."""
        self.todo.put(None)   # ends the worker thread
        self.server.destroy()
        self.own_goals.destroy()
        self.place_blocks.destroy()


def _same_verdict(judged: Judgment, request) -> bool:
    """Tell whether ``request`` repeats the verdict ``judged`` (correct, same corrections)."""
    return (judged.correct == request.correct
            and [(c.block_id, c.place_id) for c in judged.corrections]
            == [(c.block_id, c.place_id) for c in request.corrections])


def main(args=None) -> int:
    # One thread runs the goal (it waits on the world), the others take the world's
    # answers, cancel requests, models and judgments meanwhile.
    return spin_node(ExecutorNode, args, threads=4)


if __name__ == "__main__":
    sys.exit(main())
