"""
The names of the teaching graph: every topic, service and action, its type and QoS intent.

The one home of these facts. Nodes and commands both read them here, and this module
imports neither rclpy nor any message package, so the learning core, the docs test and
any tool can use it. :func:`pbd_tools.qos.profile` turns a :class:`Topic` into an rclpy
``QoSProfile``.

All nodes run in the namespace ``/pbd`` and use relative names: the learner publishes
``MODEL.name`` ("model"), which is ``MODEL.path`` ("/pbd/model"). The one exception is
ROS's standard ``/diagnostics``, an absolute name that every node publishes.

Several graphs on one ROS domain: a graph launched with ``namespace:=NAME`` runs in
``/NAME/pbd`` (its nodes' names stay relative, so nothing in them changes), and a tool
talks to it with ``PBD_NAMESPACE=NAME`` in its environment (``pbd --namespace NAME``
sets it): :func:`root` is then ``/NAME/pbd`` and every ``path`` below is under it. A
service that belongs
to one node (``~/reset_scene`` of the world) has ``node`` set: the server creates
``Service.private_name`` and clients call ``Service.name`` ("world/reset_scene").
An :class:`Action` is named the same way (the world's ``~/pick_place``); ROS 2 builds
its goal, cancel and result services and its feedback and status topics under
``<path>/_action/`` with the QoS of rclpy's action defaults.

QoS intent
----------
``latched``  reliable + transient_local, keep last ``depth``: state that a late joiner
             needs at once (the scene, the model, the last execution, the history of
             demonstrations). ``ros2 topic echo`` and our ``pbd echo`` match it.
``events``   reliable + volatile, keep last ``depth``: a stream for whoever listens now.
``sensor``   reliable + transient_local, keep last ``depth``: the camera's frames, where
             only the newest matter. Not ROS's best-effort sensor-data QoS: here a
             best-effort reader received 1 and 5 of 20 frames of 0.9 MB in two runs
             (Fast DDS sends a message larger than its shared-memory segment over UDP
             in fragments, and best effort drops a frame with any fragment lost;
             benchmarks/camera_qos_probe.py). A best-effort or volatile reader still
             matches. Transient_local, so that a reader that connects late (a
             perception node respawned) gets the newest frames from the writer's
             history by DDS's reliable protocol: a frame sent again when the reader
             matched was often lost to it (docs/graph.md, "QoS, and the late joiner's
             frame"). The graph's readers use :func:`pbd_tools.qos.subscribe_stream`.
"""
from __future__ import annotations

from dataclasses import dataclass
import os
import re

NAMESPACE = "pbd"
# The outer namespace of the graph the tools talk to ("" or unset: none, the graph is /pbd).
NAMESPACE_ENVIRONMENT = "PBD_NAMESPACE"
_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
LATCHED, EVENTS, SENSOR = "latched", "events", "sensor"


def namespace_refusal(namespace: str) -> str | None:
    """
    Return why ``namespace`` is not a valid ROS namespace ("robot1", "/fleet/robot1"), or None.

    rcl's rules (``rclpy.validate_namespace``): names of letters, digits and ``_``, none
    starting with a digit, between single slashes; "" and "/" are the root.
    """
    tokens = namespace[1:] if namespace.startswith("/") else namespace
    if not tokens:
        return None
    if len(namespace) > 200:
        return f"namespace of {len(namespace)} characters is longer than 200"
    bad = next((t for t in tokens.split("/") if not _TOKEN.match(t)), None)
    if bad is not None:
        shown = namespace if len(namespace) <= 40 else namespace[:40] + "..."
        return (f"invalid namespace {shown!r}: {bad[:40]!r} is not a name of letters, digits "
                f"and '_' that does not start with a digit" if bad else
                f"invalid namespace {shown!r}: empty name between slashes or at the end")
    return None


def root(outer: str | None = None) -> str:
    """
    Return the graph's namespace: ``/pbd``, or ``/OUTER/pbd`` under an outer namespace.

    ``outer`` None: ``$PBD_NAMESPACE`` (what ``pbd --namespace`` sets); ValueError for
    one that is no valid namespace.
    """
    outer = os.environ.get(NAMESPACE_ENVIRONMENT, "") if outer is None else outer
    refusal = namespace_refusal(outer)
    if refusal:
        raise ValueError(f"{NAMESPACE_ENVIRONMENT}: {refusal}")
    outer = outer.strip("/")
    return f"/{outer}/{NAMESPACE}" if outer else f"/{NAMESPACE}"


@dataclass(frozen=True)
class Topic:
    """A topic of the graph, relative to :data:`NAMESPACE`."""

    name: str
    type: str            # noqa: A003 (a field name); interface type, e.g. "pbd_msgs/msg/Scene"
    qos: str             # LATCHED, EVENTS or SENSOR
    depth: int
    publisher: str       # the node(s) that publish it
    description: str

    @property
    def path(self) -> str:
        """Return the absolute name: the name itself when absolute, else under :func:`root`."""
        return self.name if self.name.startswith("/") else f"{root()}/{self.name}"


@dataclass(frozen=True)
class Service:
    """A service of the graph; ``node`` is set for a node's private (``~/``) service."""

    name: str            # relative to the namespace, e.g. "judge" or "world/reset_scene"
    type: str            # noqa: A003 (a field name, as Topic.type)
    server: str          # the node that serves it
    description: str
    node: str = ""

    @property
    def path(self) -> str:
        """Return the absolute name, under :func:`root`."""
        return f"{root()}/{self.name}"

    @property
    def private_name(self) -> str:
        """Return what the serving node passes to ``create_service`` (``ActionServer``)."""
        return "~/" + self.name.split("/", 1)[1] if self.node else self.name


@dataclass(frozen=True)
class Action(Service):
    """
    An action of the graph: named, typed and served as a service is.

    ``name`` e.g. "execute_model" or "world/pick_place"; ``private_name`` is what the
    serving node passes to ``ActionServer``. An action adds the hidden topics and the
    cancel service that rcl_action makes under its name.
    """

    @property
    def feedback_topic(self) -> str:
        """Return the hidden topic of every goal's feedback (any client may read it)."""
        return f"{self.path}/_action/feedback"

    @property
    def status_topic(self) -> str:
        """Return the hidden topic with the status of every goal the server keeps."""
        return f"{self.path}/_action/status"

    @property
    def cancel_service(self) -> str:
        """Return the hidden cancel service (an all-zero goal id and stamp cancels all)."""
        return f"{self.path}/_action/cancel_goal"

    def hidden(self, part: str) -> str:
        """
        Return a hidden name of the action relative to the namespace, for a node in it.

        ``part`` "feedback", "status" or "cancel_goal": ``execute_model/_action/feedback``.
        """
        return f"{self.name}/_action/{part}"


# The demonstration history is latched deep enough to re-deliver a whole teaching
# session to a learner that restarts; the learner de-duplicates by id.
DEMONSTRATION_HISTORY = 200

SCENE = Topic("scene", "pbd_msgs/msg/Scene", LATCHED, 1, "world",
              "the scene the world shows now, with the pose of every object")
SCENE_IMAGE = Topic("scene_image", "sensor_msgs/msg/Image", LATCHED, 1, "world",
                    "a top-view picture of the table (rgb8), after every reset and placement")
# The camera over the table (the world's) and what the perception node reads from it.
CAMERA_FRAME = "pbd_camera_optical"   # the optical frame: x right, y down, z forward
TABLE_FRAME = "table"                 # the world frame of the tabletop, metres
CAMERA_IMAGE = Topic("camera/image_raw", "sensor_msgs/msg/Image", SENSOR, 10, "world",
                     "the overhead camera's colour frame (rgb8, 640x480), after every "
                     "settled change and during motion at camera_rate")
CAMERA_DEPTH = Topic("camera/depth", "sensor_msgs/msg/Image", SENSOR, 10, "world",
                     "the same frame's depth (32FC1, metres along the optical axis)")
CAMERA_INFO = Topic("camera/camera_info", "sensor_msgs/msg/CameraInfo", SENSOR, 10, "world",
                    "the camera's nominal calibration (K, P, plumb_bob with zero "
                    "distortion), with every frame, same stamp and frame_id")
CAMERA_MOUNT = Topic("camera/mount", "geometry_msgs/msg/TransformStamped", LATCHED, 1,
                     "world", "the camera's nominal pose: the optical frame in the table "
                     "frame (what /tf_static would carry)")
DETECTIONS = Topic("detections", "pbd_msgs/msg/Detections", LATCHED, 1, "perception",
                   "every block and place seen in one camera frame, stamped like it: "
                   "tracking id, kind, pixel box, table position, scored attributes")
#: The camera's stream: large, left out of a recording unless asked for (pbd record --images).
CAMERA_STREAM = (CAMERA_IMAGE, CAMERA_DEPTH, CAMERA_INFO)
PLACEMENTS = Topic("placements", "pbd_msgs/msg/Placement", EVENTS, 50, "world",
                   "every placement attempt, by the instructor or the robot")
DEMONSTRATIONS = Topic("demonstrations", "pbd_msgs/msg/Demonstration", LATCHED,
                       DEMONSTRATION_HISTORY, "observer, executor",
                       "finished demonstrations (one positive and one negative instance per "
                       "other place for every block), and corrections of executions")
SCHEMA = Topic("schema", "pbd_msgs/msg/FeatureSchema", LATCHED, 1, "observer",
               "the declared feature names, each feature's allowed values and the structure "
               "of a demonstration (one positive per block): what the learner checks")
MODEL = Topic("model", "pbd_msgs/msg/TaskModel", LATCHED, 1, "learner",
              "the promising subset, its decision tree, accuracies, step log, alternatives, "
              "suspected placements and the open question's id")
# Every model revision is also kept on a topic of its own, latched this deep: a reader
# that matches the learner late (a recorder started before the graph, but discovered by
# DDS after the learner's first models) still receives each one. /pbd/model keeps only
# the newest, so that a late joiner that acts on models (the executor) gets one.
MODEL_HISTORY = 100
MODELS = Topic("model_history", "pbd_msgs/msg/TaskModel", LATCHED, MODEL_HISTORY, "learner",
               "every model revision, oldest first, as on /pbd/model (kept deep for "
               "recorders and tools that join late)")
QUESTION = Topic("question", "pbd_msgs/msg/Question", LATCHED, 1, "learner",
                 "the robot's open question about a placement or a feature (empty id: none)")
HISTORY = Topic("history", "pbd_msgs/msg/DemonstrationHistory", LATCHED, 1, "learner",
                "every stored demonstration, its placements retracted, suspected or answered")
EXECUTIONS = Topic("executions", "pbd_msgs/msg/ExecutionReport", LATCHED, 1, "executor",
                   "the robot's last execution: which block went where, with confidence")
JUDGMENTS = Topic("judgments", "pbd_msgs/msg/Judgment", LATCHED, 50, "executor",
                  "the instructor's verdicts on executions")
PROPOSAL = Topic("proposal", "pbd_msgs/msg/Scene", LATCHED, 1, "proposer",
                 "the scene the robot asks to be shown next (active teaching)")
STATUS = Topic("status", "pbd_msgs/msg/NodeStatus", LATCHED, 20, "every node",
               "what each node accepted or refused, and why (mirrored on /diagnostics)")
# ROS's standard health topic (absolute, as diagnostic_updater and rqt_robot_monitor use
# it): each node's newest status, again every second, so a monitor that joins late sees
# every node at once and can tell a silent node from a quiet one.
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", EVENTS, 10,
                    "every node", "each node's newest status (OK, WARN, ERROR), "
                    "again every second")

JUDGE = Service("judge", "pbd_msgs/srv/Judge", "executor",
                "the instructor's verdict on an execution, once per execution, with "
                "corrections of misplaced blocks")
ANSWER_QUESTION = Service("answer_question", "pbd_msgs/srv/AnswerQuestion", "learner",
                          "answer the open question (yes/no/skip, mistake/intended/skip)")
RETRACT_DEMONSTRATION = Service("retract_demonstration", "pbd_msgs/srv/RetractDemonstration",
                                "learner", "take a demonstration or one placement back, or "
                                "restore it")
WORLD_RESET = Service("world/reset_scene", "pbd_msgs/srv/ResetScene", "world",
                      "load a scene sampled from a seed, or a given one", node="world")
WORLD_PLACE = Service("world/place_block", "pbd_msgs/srv/PlaceBlock", "world",
                      "put a block on a place, by hand or with the arm", node="world")
OBSERVER_FINISH = Service("observer/finish", "pbd_msgs/srv/FinishDemonstration", "observer",
                          "the finish button: publish the demonstration", node="observer")

PICK_PLACE = Action("world/pick_place", "pbd_msgs/action/PickPlace", "world",
                    "one pick-and-place with phase feedback (approach, grasp, carry, "
                    "release); cancel stops before the grasp or after the release",
                    node="world")
PLACE_BLOCKS = Action("world/place_blocks", "pbd_msgs/action/PlaceBlocks", "world",
                      "several pick-and-places in order, in one goal (the executor's plan); "
                      "phase feedback with the arm, done for every move; cancel stops "
                      "between moves", node="world")
EXECUTE_MODEL = Action("execute_model", "pbd_msgs/action/ExecuteModel", "executor",
                       "execute a task model (newest or a revision) block by block; cancel "
                       "stops after the current block; the result is the ExecutionReport")

TOPICS: tuple[Topic, ...] = (SCENE, SCENE_IMAGE, CAMERA_IMAGE, CAMERA_DEPTH, CAMERA_INFO,
                             CAMERA_MOUNT, DETECTIONS, PLACEMENTS, SCHEMA, DEMONSTRATIONS,
                             MODEL, MODELS, QUESTION, HISTORY, EXECUTIONS, JUDGMENTS, PROPOSAL,
                             STATUS, DIAGNOSTICS)
SERVICES: tuple[Service, ...] = (JUDGE, ANSWER_QUESTION, RETRACT_DEMONSTRATION, WORLD_RESET,
                                 WORLD_PLACE, OBSERVER_FINISH)
ACTIONS: tuple[Action, ...] = (PICK_PLACE, PLACE_BLOCKS, EXECUTE_MODEL)
