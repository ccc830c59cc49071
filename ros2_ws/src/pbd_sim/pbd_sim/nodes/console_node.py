"""
The console node: the teaching console (a web page on localhost) as a node of the graph.

Serves :mod:`pbd_sim.console` on ``http://127.0.0.1:<port>/``: the world's picture and
every block and place with its Table I attributes; the instructor demonstrates by
choosing a block, then a place (``world/place_block``, placed by "instructor", by hand),
undoes a move (the scene is reloaded and the other moves replayed) and presses Finish
(``observer/finish``, instructor "human"). The page shows the learner's ``model`` live
(subset and scores, accuracies, decision tree, alternatives), the robot's ``proposal``,
and each execution (``executions``, before/after pictures from ``scene_image``) with
Correct / Wrong buttons that call ``judge``, as ``pbd judge`` does; blocks the robot
misplaced can be moved to where they belong first, and Wrong sends those corrections
with the verdict. After a verdict the next scene is loaded: the robot's proposal when it
has an unused one, else seed k. The learner's open ``question`` is shown with a button
per answer (``answer_question``, as ``pbd answer`` does), and its ``history`` of
demonstrations with Retract / Restore buttons (``retract_demonstration``, as
``pbd demos retract`` does). While the robot executes, the feedback of the executor's
``execute_model`` action (read from its feedback topic, whoever sent the goal) is a
progress line, and Stop cancels the execution (the action's cancel service, as
``pbd cancel`` does): it ends after the current block. What the robot sees is shown
beside: the camera's frame (``camera/image_raw``) with the boxes of the perception node's
``detections`` and each object's attributes as read, a reading scored below
``low_confidence`` marked, and said in a sentence by the Finish button ("Before you
finish, look: the robot is not sure of block-3's background_color (red, 62%; maybe
green)"), so that a person checks it before the demonstration is sent. Camera frames are
sent to the page as JPEG, at most ``camera_fps`` a second (the newest frame passed over
is sent at its turn, or at once when the detections of it come: the frame after the
last move is never lost; :class:`pbd_sim.console.images.FrameGate`), and the newest
``CAMERA_FRAMES_KEPT`` (8) are kept.

Parameters
----------
port : int, default 8080     0: pick a free port (the URL is printed and logged)
seed : int, default 1        the console's k-th scene is sampled from seed + k
step_timeout : float, default 120.0  bound (s) on each service call
camera : bool, default True  show what the robot sees: the camera's frames (the world
                             renders them only while someone reads them) and detections
low_confidence : float, default 0.9  a reading whose best value scores below this is
                             uncertain: marked, and named before Finish (0: never; 1: always
                             but for certain ones)
camera_fps : float, default 4.0  at most this many camera frames a second go to the page
                             (each is a JPEG and a new page state); 0: every frame
session : str, default ""    the teaching session: a scene, placement, proposal, model,
                             question, demonstration history, execution report or verdict
                             that names another one (another graph in this namespace) is
                             refused, WARN (:mod:`.saved_state`), and never shown; its
                             service calls name it (another graph's servers refuse them)

"""
from __future__ import annotations

import sys
import threading

from action_msgs.msg import GoalStatus, GoalStatusArray
from action_msgs.srv import CancelGoal
import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import Image

from pbd_learner.id3 import DecisionTree
from pbd_learner.questions import FEATURE, PLACEMENT
from pbd_msgs.action import ExecuteModel
from pbd_msgs.msg import (Correction, DemonstrationHistory, Detections, ExecutionReport, Judgment,
                          Placement, Question, Scene as SceneMsg, TaskModel)
from pbd_msgs.srv import (AnswerQuestion, FinishDemonstration, Judge, PlaceBlock, ResetScene,
                          RetractDemonstration)
from pbd_tools import graph
from pbd_tools.health import Health, refused_foreign
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.protocol import call, ProtocolError, service_client, teaching_clients
from pbd_tools.qos import (action_feedback_profile, action_status_profile, profile,
                           subscribe_stream)
from pbd_tools.spin import spin_node

from .camera_msgs import image_array, RGB8
from .saved_state import own_session_param
from .scene_msgs import received_scene, scene_from_msg, scene_to_msg
from ..console.console_graph import GraphError
from ..console.images import FrameGate, ImageStore, jpeg_bytes, png_bytes, top_view_pixels
from ..console.page_view import CAMERA_FRAMES_KEPT, finite_or_none, LOW_CONFIDENCE
from ..console.server import ConsoleServer
from ..console.teaching_session import TeachingSession
from ..matching_task import FEATURE_NAMES

PARAMETERS = (
    Param("port", 8080, "HTTP port on 127.0.0.1 (0: a free one)", read_only=True,
          minimum=0, maximum=65535),
    Param("seed", 1, "the console's k-th scene is sampled from seed + k", read_only=True,
          minimum=0),
    Param("step_timeout", 120.0, "bound in seconds on each service call", read_only=True,
          check=lambda t: None if t > 0 else "step_timeout must be positive"),
    Param("camera", True, "show what the robot sees (reads the camera, which the world then "
          "renders)", read_only=True),
    Param("low_confidence", LOW_CONFIDENCE, "a reading scored below this is marked uncertain "
          "and named before Finish", read_only=True,
          check=lambda v: None if 0.0 <= v <= 1.0 else "low_confidence must be in [0, 1]"),
    Param("camera_fps", 4.0, "at most this many camera frames a second go to the page "
          "(0: every frame)", read_only=True,
          check=lambda v: None if v >= 0.0 else "camera_fps must be 0 or positive"),
    own_session_param("console"),
)


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def model_view(msg: TaskModel) -> dict:
    """Return what the page shows of a TaskModel (JSON-able)."""
    scores = list(msg.scores)
    try:
        tree = DecisionTree.from_nodes(msg.tree, FEATURE_NAMES).to_text() if msg.tree else ""
    except ValueError as err:
        tree = f"(tree not readable: {err})"
    return {
        "revision": int(msg.revision), "strategy": msg.strategy,
        "subset": [{"feature": f, "score": finite_or_none(scores[i]) if i < len(scores) else None}
                   for i, f in enumerate(msg.subset)],
        "train_accuracy": finite_or_none(msg.train_accuracy),
        "test_accuracy": finite_or_none(msg.test_accuracy) if msg.has_test_accuracy else None,
        "demonstrations": int(msg.demonstrations), "converged": bool(msg.converged),
        "has_tree": bool(msg.tree), "tree": tree,
        "alternatives": [list(a.features) for a in msg.alternatives],
        "steps": [{"phase": s.phase, "action": s.action, "feature": s.feature,
                   "criterion": s.criterion, "score": finite_or_none(s.score), "reason": s.reason}
                  for s in msg.steps],
        "last_demonstration_id": msg.last_demonstration_id,
        "open_question_id": msg.open_question_id,
    }


def execution_view(msg: ExecutionReport) -> dict:
    return {"execution_id": msg.execution_id, "scene_id": msg.scene_id,
            "model_revision": int(msg.model_revision), "success": bool(msg.success),
            "message": msg.message,
            "placements": [{"block_id": p.block_id, "place_id": p.place_id or None,
                            "decision": p.decision, "confidence": finite_or_none(p.confidence),
                            "moved": bool(p.moved), "error": p.error} for p in msg.placements]}


def progress_view(feedback) -> dict:
    """Turn one ``execute_model`` feedback message into what the page shows."""
    return {"execution_id": feedback.execution_id, "model_revision": int(feedback.model_revision),
            "index": int(feedback.index), "total": int(feedback.total),
            "block_id": feedback.block_id, "place_id": feedback.place_id or None,
            "phase": feedback.phase}


# goal states of an execution that has not ended yet
RUNNING = (GoalStatus.STATUS_ACCEPTED, GoalStatus.STATUS_EXECUTING, GoalStatus.STATUS_CANCELING)


def question_view(msg: Question) -> dict | None:
    """Return what the page shows of the open Question (None: none open)."""
    kinds = {Question.KIND_FEATURE: FEATURE, Question.KIND_PLACEMENT: PLACEMENT}
    if not msg.question_id or msg.kind not in kinds:
        return None
    return {"question_id": msg.question_id, "kind": kinds[msg.kind], "text": msg.text,
            "reason": msg.reason, "feature": msg.feature,
            "demonstration_id": msg.demonstration_id, "block_id": msg.block_id,
            "place_id": msg.place_id, "suggested_place_id": msg.suggested_place_id,
            "confidence": finite_or_none(msg.confidence)}


def history_view(msg: DemonstrationHistory) -> list[dict]:
    """Return what the page shows of the learner's stored demonstrations."""
    return [{"demonstration_id": d.demonstration_id, "instructor": d.instructor,
             "scene_id": d.scene_id, "retracted": bool(d.retracted),
             "placements": [{"block_id": p.block_id, "place_id": p.place_id,
                             "retracted": bool(p.retracted), "suspected": bool(p.suspected),
                             "suggested_place_id": p.suggested_place_id,
                             "confidence": finite_or_none(p.confidence), "answer": p.answer}
                            for p in d.placements]}
            for d in msg.demonstrations]


class RosGraph:
    """
    The session's ``graph``: world, observer, executor and learner services (blocking calls).

    Every request names the console's teaching ``session`` (``session_id``): the servers of
    another graph in this namespace refuse it.
    """

    def __init__(self, node: Node, group, timeout: float, session: str = ""):
        self.timeout, self._node, self.session = timeout, node, session
        (self._reset, self._place, self._finish, self._judge,
         self._answer) = teaching_clients(node, group)
        self._retract = service_client(node, graph.RETRACT_DEMONSTRATION, group)
        self._cancel = node.create_client(CancelGoal, graph.EXECUTE_MODEL.hidden("cancel_goal"),
                                          callback_group=group)

    def _call(self, client, request, what):
        try:
            # A person would rather read "the robot is executing ..." than wait for it.
            return call(client, request, what, self.timeout, retry_busy=False,
                        node=self._node)
        except ProtocolError as err:
            raise GraphError(str(err)) from None

    def reset(self, seed=None, scene=None):
        request = (ResetScene.Request(use_given_scene=True, scene=scene_to_msg(scene))
                   if scene is not None else ResetScene.Request(seed=int(seed)))
        request.requester, request.session_id = "console", self.session
        answer = self._call(self._reset, request, "load the scene")
        if not answer.success:
            raise GraphError(f"the world refused the scene: {answer.message}")
        return scene_from_msg(answer.scene)

    def place(self, block_id, place_id):
        answer = self._call(self._place, PlaceBlock.Request(
            block_id=block_id, place_id=place_id, placed_by=Placement.PLACED_BY_INSTRUCTOR,
            use_arm=False, requester="console", session_id=self.session), f"place {block_id}")
        return answer.success, answer.message

    def finish(self):
        # The observer may still be reading the last placement events (they travel on a
        # topic, the service answer does not wait for them): retry a bounded number of times.
        for _ in range(50):
            answer = self._call(self._finish, FinishDemonstration.Request(
                instructor="human", session_id=self.session), "finish the demonstration")
            if answer.success or "not placed" not in answer.message:
                break
            threading.Event().wait(0.1)
        return answer.success, answer.message, answer.demonstration_id

    def judge(self, execution_id, correct, comment, corrections):
        answer = self._call(self._judge, Judge.Request(
            execution_id=execution_id, correct=correct, comment=comment,
            corrections=[Correction(block_id=b, place_id=q) for b, q in corrections],
            session_id=self.session), "judge the execution")
        return answer.accepted, answer.message

    def answer(self, question_id, answer):
        reply = self._call(self._answer, AnswerQuestion.Request(
            question_id=question_id, answer=answer, session_id=self.session),
            "answer the question")
        return reply.accepted, reply.message

    def retract(self, demonstration_id, block_id, restore):
        reply = self._call(self._retract, RetractDemonstration.Request(
            demonstration_id=demonstration_id, block_id=block_id, restore=restore,
            session_id=self.session),
            "restore the demonstration" if restore else "retract the demonstration")
        return reply.accepted, reply.message

    def cancel(self) -> int:
        # no goal named: every goal of the executor's action (there is one at a time)
        reply = self._call(self._cancel, CancelGoal.Request(), "stop the execution")
        return len(reply.goals_canceling)


def detections_view(msg: Detections) -> list[dict]:
    """
    Return the objects of a Detections message as the page shows them.

    Each: ``id``, ``kind``, ``box`` (centre x, centre y, width, height in pixels),
    ``position`` (table frame, m) and ``readings``: per attribute its best value and
    score, and the next best (``runner_up``, "" when there is none).
    """
    objects = []
    for d in msg.detections:
        readings = []
        for reading in d.attributes:
            ranked = sorted(reading.results, key=lambda h: -h.score)
            if not ranked:
                continue
            readings.append({"attribute": reading.attribute, "value": ranked[0].class_id,
                             "score": finite_or_none(ranked[0].score) or 0.0,
                             "runner_up": ranked[1].class_id if len(ranked) > 1 else ""})
        objects.append({"id": d.id, "kind": d.kind,
                        "box": [finite_or_none(v) or 0.0 for v in (
                            d.bbox.center_x, d.bbox.center_y, d.bbox.size_x, d.bbox.size_y)],
                        "position": [finite_or_none(v) or 0.0 for v in (
                            d.position.x, d.position.y, d.position.z)],
                        "readings": readings})
    return objects


class ConsoleNode(Node):

    def __init__(self, **kwargs):
        super().__init__("console", **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.own_session = p["session"]
        self.health = Health(self)
        group = ReentrantCallbackGroup()
        timeout = float(p["step_timeout"])
        self.images = ImageStore()
        self.camera = ImageStore(CAMERA_FRAMES_KEPT, "jpg")
        self.frames = FrameGate(p["camera_fps"])
        self.session = TeachingSession(RosGraph(self, group, timeout, p["session"]),
                                       seed=p["seed"], wait_timeout=max(300.0, 3 * timeout),
                                       low_confidence=p["low_confidence"])
        port = p["port"]
        try:
            self.server = ConsoleServer(self.session, self.images, port=port,
                                        camera=self.camera)
        except OSError as err:
            raise OSError(f"127.0.0.1:{port}: {err.strerror or err} (choose another with "
                          f"-p port:=N, or 0 for a free one)") from None
        subs = [(SceneMsg, graph.SCENE, self._on_scene),
                (Placement, graph.PLACEMENTS, self._on_placement),
                (Image, graph.SCENE_IMAGE, self._on_image),
                (TaskModel, graph.MODEL, self._on_model),
                (ExecutionReport, graph.EXECUTIONS, self._on_execution),
                (Judgment, graph.JUDGMENTS, self._on_judgment),
                (SceneMsg, graph.PROPOSAL, self._on_proposal),
                (Question, graph.QUESTION, self._on_question),
                (DemonstrationHistory, graph.HISTORY, self._on_history),
                (Detections, graph.DETECTIONS, self._on_detections)]
        if p["camera"]:
            subscribe_stream(self, Image, graph.CAMERA_IMAGE, self._on_camera_frame,
                             callback_group=group)
            if p["camera_fps"] > 0:   # a frame held by the gate goes out at its turn
                self.create_timer(self.frames.interval / 2, self._camera_due,
                                  callback_group=group)
        for msg_type, topic, callback in subs:
            self.create_subscription(msg_type, topic.name, callback, profile(topic),
                                     callback_group=group)
        self.create_subscription(
            ExecuteModel.Impl.FeedbackMessage, graph.EXECUTE_MODEL.hidden("feedback"),
            lambda msg: self.session.on_progress(progress_view(msg.feedback)),
            action_feedback_profile(),
            callback_group=group)
        self.create_subscription(GoalStatusArray, graph.EXECUTE_MODEL.hidden("status"),
                                 self._on_goal_status, action_status_profile(),
                                 callback_group=group)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()
        self.get_logger().info(f"teaching console at {self.server.url}")
        print(f"teaching console: {self.server.url}", flush=True)

    def _on_scene(self, msg: SceneMsg) -> None:
        if self._foreign(msg, f"scene {msg.scene_id[:40]}"):
            return      # another graph's world, in this namespace: never shown
        scene = received_scene(msg, self.get_logger())
        if scene is None:
            return
        poses = {o.id: (o.pose.position.x, o.pose.position.y, o.pose.position.z)
                 for o in list(msg.blocks) + list(msg.places)}
        self.session.on_scene(scene, _stamp(msg.header), poses, top_view_pixels)

    def _on_placement(self, msg: Placement) -> None:
        if self._foreign(msg, f"placement of {msg.block_id[:40]} in {msg.scene_id[:40]}"):
            return
        p = msg.final_pose.position
        self.session.on_placement(msg.scene_id, msg.block_id, msg.placed_by, msg.success,
                                  _stamp(msg.header), (p.x, p.y, p.z), top_view_pixels)

    def _on_image(self, msg: Image) -> None:
        if msg.encoding != "rgb8" or len(msg.data) != msg.height * msg.step:
            self.get_logger().error(f"ignoring a scene image with encoding {msg.encoding!r} "
                                    f"and {len(msg.data)} bytes (rgb8 expected)")
            return
        rows = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)
        rgb = rows[:, :3 * msg.width].reshape(msg.height, msg.width, 3)
        key = str(_stamp(msg.header))
        self.images.add(key, png_bytes(rgb), msg.width, msg.height)
        self.session.on_image(key, msg.width, msg.height)

    def _on_camera_frame(self, msg: Image) -> None:
        if str(_stamp(msg.header)) in self.camera:
            return     # the same frame again (from a volatile subscription beside)
        if (taken := self.frames.offer(msg)) is not None:
            self._show_frame(taken)

    def _camera_due(self) -> None:
        if (held := self.frames.due()) is not None:
            self._show_frame(held)

    def _on_detections(self, msg: Detections) -> None:
        key = str(_stamp(msg.header))
        # the frame they were read in, if the gate holds it: the boxes need it now
        held = self.frames.release(lambda frame: str(_stamp(frame.header)) == key)
        if held is not None:
            self._show_frame(held)
        self.session.on_detections(key, detections_view(msg))

    def _show_frame(self, msg: Image) -> None:
        key = str(_stamp(msg.header))
        try:
            rgb = image_array(msg, RGB8)
        except ValueError as err:
            self.get_logger().warning(f"ignoring a camera frame: {err}")
            return
        self.camera.add(key, jpeg_bytes(rgb), msg.width, msg.height)
        self.session.on_camera_frame(key, msg.width, msg.height)

    def _foreign(self, msg, what: str) -> bool:
        return refused_foreign(self.health, self.own_session, msg.session_id, what)

    def _on_model(self, msg: TaskModel) -> None:
        if not self._foreign(msg, f"model {msg.revision}"):
            self.session.on_model(model_view(msg))

    def _on_execution(self, msg: ExecutionReport) -> None:
        if not self._foreign(msg, f"execution report {msg.execution_id[:40]}"):
            self.session.on_execution(execution_view(msg))

    def _on_goal_status(self, msg: GoalStatusArray) -> None:
        """No execution goal runs any more (ended, refused or failed): no progress line."""
        if not any(g.status in RUNNING for g in msg.status_list):
            self.session.on_progress(None)

    def _on_judgment(self, msg: Judgment) -> None:
        if not self._foreign(msg, f"judgment of {msg.execution_id[:40]}"):
            self.session.on_judgment(msg.execution_id, msg.correct, msg.comment)

    def _on_question(self, msg: Question) -> None:
        if not self._foreign(msg, f"question {msg.question_id[:40]}"):
            self.session.on_question(question_view(msg))

    def _on_history(self, msg: DemonstrationHistory) -> None:
        if not self._foreign(msg, "demonstration history"):
            self.session.on_history(history_view(msg))

    def _on_proposal(self, msg: SceneMsg) -> None:
        if self._foreign(msg, f"proposal {msg.scene_id[:40]}"):
            return      # another graph's proposer: never shown to this one's person
        scene = received_scene(msg, self.get_logger(), "proposal")
        if scene is not None:
            self.session.on_proposal(scene)

    def close(self) -> None:
        self.server.stop()


def main(args=None) -> int:
    # OSError: the port is taken.
    return spin_node(ConsoleNode, args, threads=4, refused=(OSError,))


if __name__ == "__main__":
    sys.exit(main())
