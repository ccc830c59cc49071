"""
The world node: owns the pybullet tabletop and carries out placements.

Services ``~/reset_scene`` (sample a scene from a seed, under a new id every time:
:mod:`pbd_sim.scene_ids`; or load a given one, which keeps its id) and
``~/place_block`` (move a block onto a place, by hand or with the arm; used by the
observer's and console's placements), and the action ``~/pick_place``: the same move
(one piece of code does both), with feedback on each phase as it begins (approach,
grasp, carry, release). Cancelling a ``pick_place`` goal stops at a safe point: before
the grasp, the block stays untouched where it stands (result: not placed, goal
canceled); once the block is held the move runs on to the release, and the goal ends
canceled with the placement in the result. A block is never left floating. The action
``~/place_blocks`` makes several such moves in one goal, in order (the executor's whole
plan in one exchange): each move is a ``pick_place`` goal's, with request id
``<request_id>/<block id>``, and reports ``done`` with its outcome as feedback (with the
arm, the phases too; by hand they pass at once and are not sent); cancel takes effect
between moves. A goal may name the points instead of the block's pose (``at_poses``;
``place_blocks``: ``pick_poses`` and ``place_poses``, one of each per move, or none): the
arm picks whatever block the pad touches at the pick point and releases it at the place
point (:meth:`TabletopWorld.place_block`'s ``poses``); a pose that is not finite is
refused. A finished goal's result is kept ``pbd_tools.spin.RESULT_KEPT`` s (60) for a
late result request (rclpy's default is 900 s). With the arm, the last move of a goal
(or a move on its own) ends with the arm parked out of the camera's view before the
move's picture is taken, so the picture of an execution's end shows every block. The
world does one thing at a time: a reset, a placement or a goal waits for the one running.
Publishes the scene on ``scene`` (latched) and every placement attempt on ``placements``, and a
top-view picture of the table on ``scene_image`` (latched ``sensor_msgs/Image``, rgb8)
after every reset and every placement, stamped like the scene or placement it shows.
Pictures are rendered only while someone subscribes (a render costs about as much as a
placement by hand); a new subscriber is sent the current picture when it connects.
``scene_image`` is the console's picture: a clean view that a person clicks on, not the
robot's sensor.

The camera
----------
A calibrated RGB-D camera over the table (:mod:`pbd_sim.camera`) publishes a frame after
every settled change (a scene load, a placement: stamped like the scene or placement,
as the picture is) and, while a block is moving, at ``camera_rate``: the colour image on
``camera/image_raw`` (rgb8), the depth on ``camera/depth`` (32FC1, metres),
``camera/camera_info`` (the nominal calibration; same stamp and frame_id as the
images), all reliable and volatile (``pbd_tools.graph``, "sensor", says why not best
effort). A reader that connects is sent the newest frame (the late joiner's frame;
rendered then if nobody read it before). Every call into pybullet runs in one thread
(:class:`WorldThread`: the EGL renderer needs it). The camera's nominal pose is latched
on ``camera/mount``. Frames are rendered
only while someone reads the image or the depth (a render costs 45-100 ms), with the
scene's seeded appearance (``camera_noise``) and pybullet's EGL renderer where it loads,
TinyRenderer otherwise; the hardware id on ``/diagnostics`` says which.

Parameters
----------
task : str, default "task1"
    The matching rule scenes are sampled for (every block gets exactly one matching
    place). The learner never sees it.
gui : bool, default False
    Open the pybullet GUI window instead of running headless.
image_width, image_height : int, default 640, 400
    Size of the ``scene_image`` pictures (0 for either: publish none).
speed : float, default 0.0
    Run the physics at this multiple of real time (1.0: the arm moves as fast as the real
    one, to watch it or stop it in time; 0: as fast as the computer can).
execution_lease : float, default 600.0
    Seconds after which an execution's ownership of the world ends even without its report
    (a dead executor must not lock the world for good).
camera_rate : float, default 2.0
    Frames per second while a block moves (0.0: a frame after each settled change only;
    ``camera_rate:=0`` is an integer to ROS, refused for this double parameter).
camera_noise : str, default "realistic"
    How the camera sees the scene: "none", "realistic" or "hard" (light, shades, pixel
    noise and blur, the camera's pose within its calibration error; seeded by the scene).
session : str, default ""
    Keep the world's state in ``world.json`` of this session (:mod:`pbd_tools.session_folders`)
    and restore it on start; "" keeps it in memory only.

One owner at a time
-------------------
A reset with ``requester="executor"`` and ``request_id=<execution id>`` starts that
execution's ownership of the world. Until the world sees that execution's report on
``executions`` (or the executor resets for a new execution, or ``execution_lease``
passes), it refuses, with ``busy=true`` and the reason, every reset and ``place_block``
whose requester is not ``"executor"`` and every ``pick_place`` move whose ``request_id``
is not the execution id or ``<execution id>/<anything>``. With no such reset there is no
ownership and nothing is refused for it. A reset asked by the executor while a
demonstration is in progress (instructor placements in the current scene and no
``Demonstration`` of it seen on ``demonstrations``) is refused with ``busy=true`` too.
A placement is refused when its ``scene_id`` names another scene than the current one
("" means the current one), or when its block was already placed since the last reset.
With ``session`` set, a report on ``executions`` or a demonstration on ``demonstrations``
that names another teaching session (``session_id``: another graph in this namespace) is
refused with a WARN (:func:`pbd_tools.session_folders.foreign_session`): it neither ends
an ownership nor a demonstration in progress here. Its own scenes and placements name
its session (``session_id``), so that another graph's observer refuses them in turn. A
reset, placement or goal that names another session is refused before anything, its
answer not kept (:func:`pbd_tools.health.refused_request`; a goal is aborted with the
reason, as one meant for another scene is). Demonstrations are read from their bytes, as
the learner reads them: bytes of another pbd_msgs build (DDS matches a type by its name)
are refused with a WARN, not a crash.

Idempotent requests: a reset, placement or goal whose non-empty ``request_id`` was
answered before gets that answer again and nothing is done (the last 256 answers of
placements and goals, 16 of resets; answers refused as busy are not kept, a retry may
succeed).

Restart: with ``session`` set the world saves after every change the scene as published,
the scene-id counter, the blocks placed (where, by whom, their poses), the ownership,
the scenes demonstrated and the answers. On start it loads that scene, sets the placed
blocks back on their places directly, republishes the scene latched with the same id
and stamp (a reader sees the same load, not a new one). Placements are events, not
latched: every reader that connects (a restarted observer, or any reader of a restarted
world) is sent the placements made so far in the current scene (the readers connected
already get them again: the same messages, the same stamps).

"""
from __future__ import annotations

from collections import deque, OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
import json
import math
import sys
import threading
import time

from geometry_msgs.msg import TransformStamped
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from pbd_learner.nodes.schema_msgs import read_demonstration
from pbd_learner.schema import MAX_INSTANCES
from pbd_msgs.action import PickPlace, PlaceBlocks
from pbd_msgs.msg import (Demonstration, ExecutionReport, MoveOutcome, Placement,
                          Scene as SceneMsg)
from pbd_msgs.srv import PlaceBlock, ResetScene
from pbd_tools import graph
from pbd_tools.bounded import first_too_long, quote
from pbd_tools.health import ERROR, Health, refused_foreign, refused_request, WARN
from pbd_tools.message_data import message_from_data, message_to_ordereddict
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile
from pbd_tools.session_folders import json_line, state_file, StateFile
from pbd_tools.spin import quiet_at_shutdown, RESULT_KEPT, spin_node

from .camera_msgs import camera_info_msg, depth_msg, image_msg, mount_msg
from .saved_state import session_param
from .scene_msgs import pose_msg, scene_from_msg, scene_to_msg
from ..camera import CAMERA_NOISE
from ..matching_task import scene_from_seed, TASKS
from ..scene_ids import SceneIds
from ..world import TabletopWorld

EXECUTOR = "executor"
ANSWERS_KEPT = 256      # per kind of request (place, pick_place) ...
# ... but a reset's answer holds its whole scene (about 7 kB): 256 of them made world.json
# 4 MB, written again on every placement (the soak's world spent most of its time in
# json). A retry comes within its call's deadline, a few resets later at most.
RESET_ANSWERS_KEPT = 16
DEMONSTRATED_KEPT = 256


def move_poses(request) -> tuple | None:
    """Return a PickPlace goal's (pick, release) points, or None; ValueError if not finite."""
    if not getattr(request, "at_poses", False):
        return None
    points = tuple((p.position.x, p.position.y, p.position.z)
                   for p in (request.pick_pose, request.place_pose))
    if not all(math.isfinite(v) for point in points for v in point):
        raise ValueError("a pick or place pose is not finite")
    return points


def given_scene(msg: SceneMsg) -> SceneMsg:
    """
    Return a ``reset_scene`` request's given scene, or raise ValueError for one refused.

    A scene to demonstrate in needs a block and a place (a table with none teaches
    nothing; the library still loads one, to picture the empty table), and its ids are
    bounded (``pbd_tools.bounded.ID_CHARS``): they are published, kept and quoted.
    """
    if not msg.blocks or not msg.places:
        raise ValueError(f"the scene {quote(msg.scene_id)} has {len(msg.blocks)} blocks "
                         f"and {len(msg.places)} places: a scene needs at least one of each")
    too_long = first_too_long([("scene id", msg.scene_id)]
                              + [("object id", o.id) for o in [*msg.blocks, *msg.places]])
    if too_long:
        raise ValueError(too_long)
    return msg


PARAMETERS = (
    Param("task", "task1", "matching rule scenes are sampled for", read_only=True,
          choices=tuple(TASKS)),
    Param("gui", False, "open the pybullet GUI", read_only=True),
    Param("image_width", 640, "width of the scene_image pictures (0: none)", read_only=True,
          minimum=0),
    Param("image_height", 400, "height of the scene_image pictures (0: none)", read_only=True,
          minimum=0),
    Param("speed", 0.0, "physics at this multiple of real time (0: as fast as possible)",
          read_only=True, minimum=0.0),
    Param("camera_rate", 2.0, "camera frames per second while a block moves (0.0: after each "
          "settled change only)", read_only=True, minimum=0.0, maximum=30.0),
    Param("camera_noise", "realistic", "how the camera sees the scene: light, shades, noise, "
          "its calibration error", read_only=True, choices=CAMERA_NOISE),
    Param("execution_lease", 600.0, "seconds an execution owns the world without its report",
          read_only=True, minimum=0.001),
    session_param("world"),
)


@dataclass
class Ownership:
    """The execution that owns the world: its id, its scene, since when (epoch seconds)."""

    execution_id: str
    scene_id: str
    since: float

    def owns(self, kind: str, request) -> bool:
        """Whether ``request`` (a reset, place or pick_place goal) comes from this execution."""
        if kind != "pick_place" and getattr(request, "requester", "") == EXECUTOR:
            return True
        rid = request.request_id
        return rid == self.execution_id or rid.startswith(self.execution_id + "/")

    def busy(self) -> str:
        return (f"the robot is executing {self.execution_id} in scene {self.scene_id}; "
                "wait for its report or cancel it")


class Answers:
    """
    The last answers to requests with a request id, by kind (module docstring).

    Each answer is kept with its JSON, made once: the answers are most of world.json
    (about 150 kB after 20 demonstrations), and encoding all of them again took about 5
    ms of every placement.
    """

    def __init__(self, saved: dict | None = None):
        self._by_kind: dict[str, OrderedDict] = {}
        for kind, items in (saved or {}).items():
            for request_id, answer in items:
                self.put(kind, request_id, answer)

    def get(self, kind: str, request_id: str) -> dict | None:
        kept = self._by_kind.get(kind, {}).get(request_id) if request_id else None
        return None if kept is None else kept[0]

    def put(self, kind: str, request_id: str, answer: dict) -> None:
        if not request_id or answer.get("busy"):
            return
        kept = self._by_kind.setdefault(kind, OrderedDict())
        kept[request_id] = (answer, json_line([request_id, answer]))
        while len(kept) > (RESET_ANSWERS_KEPT if kind == "reset" else ANSWERS_KEPT):
            kept.popitem(last=False)

    def data(self) -> dict:
        return {kind: [[r, a] for r, (a, _) in kept.items()]
                for kind, kept in self._by_kind.items()}

    def json(self) -> str:
        """Return :meth:`data` as JSON text, from the answers' JSON made when they came."""
        return "{" + ",".join(
            f"{json.dumps(kind)}:[{','.join(text for _, text in kept.values())}]"
            for kind, kept in sorted(self._by_kind.items())) + "}"


class WorldThread:
    """
    A pybullet world used from one thread only: every call into it runs in its thread.

    pybullet's EGL renderer draws only the bodies made in the thread that loaded it, and
    a frame asked for from another thread hangs (seen here: a scene loaded from a service
    thread was missing from the frames), while the node serves requests on two threads.
    So the world is made in a thread of its own and every method call and attribute read
    on it is run there, as is setting one (a call from that thread itself, a placement
    listener's or a progress callback's, runs at once). :meth:`after_each_step` runs a
    function after
    every physics step, in that thread: the camera's frames during a motion.
    """

    def __init__(self, make, *args, **kwargs):
        self._thread: threading.Thread | None = None
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="world")
        self._world = self.call(self._make, make, args, kwargs)

    def _make(self, make, args, kwargs):
        self._thread = threading.current_thread()
        return make(*args, **kwargs)

    def call(self, fn, *args, **kwargs):
        """Return ``fn(*args, **kwargs)``, run in the world's thread."""
        if threading.current_thread() is self._thread:
            return fn(*args, **kwargs)
        return self._pool.submit(fn, *args, **kwargs).result()

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        value = self.call(getattr, self._world, name)
        if callable(value) and not isinstance(value, type):
            return lambda *args, **kwargs: self.call(value, *args, **kwargs)
        return value

    def __setattr__(self, name, value):
        if name.startswith("_"):
            object.__setattr__(self, name, value)
        else:
            self.call(setattr, self._world, name, value)

    def after_each_step(self, hook) -> None:
        """Run ``hook()`` after every physics step of the world's client."""
        bc = self._world.bc
        step = bc.stepSimulation

        def stepped(*args, **kwargs):
            result = step(*args, **kwargs)
            hook()
            return result
        bc.stepSimulation = stepped

    def shutdown(self) -> None:
        self._pool.shutdown()


class WorldNode(Node):

    def __init__(self, **kwargs):
        super().__init__("world", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.rule = TASKS[self.p["task"]]
        self.world = WorldThread(TabletopWorld, gui=self.p["gui"], speed=self.p["speed"],
                                 camera_noise=self.p["camera_noise"], renderer="auto")
        self._busy = threading.RLock()   # pybullet and the scene: one user at a time
        self._state = threading.RLock()  # what is saved; held briefly, never while moving
        self._last_placement = Placement()
        self.scene_ids = SceneIds()   # a new id for every seeded reset
        self.owner: Ownership | None = None
        self.answers = Answers()
        self.demonstrated: deque[str] = deque(maxlen=DEMONSTRATED_KEPT)
        self._scene_published: SceneMsg | None = None
        self._scene_data: tuple[SceneMsg | None, dict | None] = (None, None)  # its data
        self._placements: list[Placement] = []      # published in the current scene
        self._placed_by: dict[str, str] = {}        # block -> who placed it (current scene)
        self._world_part: dict = {}                 # saved world state, kept under _busy
        self.store = StateFile(state_file(self.p["session"], "world.json"))
        self.world.add_listener(self._on_placement)
        self.scene_pub = self.create_publisher(SceneMsg, graph.SCENE.name, profile(graph.SCENE))
        self.placement_pub = self.create_publisher(
            Placement, graph.PLACEMENTS.name, profile(graph.PLACEMENTS),
            event_callbacks=PublisherEventCallbacks(matched=self._on_placements_matched))
        self._shown_header: Header | None = None   # what the current picture shows
        self.image_pub = self.create_publisher(
            Image, graph.SCENE_IMAGE.name, profile(graph.SCENE_IMAGE),
            event_callbacks=PublisherEventCallbacks(matched=self._on_image_matched))
        self._start_camera()
        self.health = Health(self, hardware_id=f"pybullet tabletop; camera {self._camera_name}")
        self._restore(self.store.load())
        self.create_subscription(ExecutionReport, graph.EXECUTIONS.name, self._on_execution,
                                 profile(graph.EXECUTIONS))
        # Raw, as the learner's: bytes of another pbd_msgs build are refused with a WARN.
        self.create_subscription(Demonstration, graph.DEMONSTRATIONS.name,
                                 self._on_demonstration, profile(graph.DEMONSTRATIONS), raw=True)
        # Reentrant: a cancel request must be taken while a goal moves the arm.
        group = ReentrantCallbackGroup()
        self.create_service(ResetScene, graph.WORLD_RESET.private_name, self._reset,
                            callback_group=group)
        self.create_service(PlaceBlock, graph.WORLD_PLACE.private_name, self._place,
                            callback_group=group)
        self.pick_place = ActionServer(self, PickPlace, graph.PICK_PLACE.private_name,
                                       quiet_at_shutdown(PickPlace, self._pick_place),
                                       callback_group=group, result_timeout=RESULT_KEPT,
                                       cancel_callback=lambda goal: CancelResponse.ACCEPT)
        self.place_blocks = ActionServer(self, PlaceBlocks, graph.PLACE_BLOCKS.private_name,
                                         quiet_at_shutdown(PlaceBlocks, self._place_blocks),
                                         callback_group=group, result_timeout=RESULT_KEPT,
                                         cancel_callback=lambda goal: CancelResponse.ACCEPT)
        self.get_logger().info(f"tabletop ready (scenes for {self.rule.name})")

    # ---------------------------------------------------------------- state file
    def _remember_world(self) -> None:
        """Take the world's part of the state (called under ``_busy``, after each change)."""
        self._world_part = {
            "token": self.scene_ids.token, "resets": self.scene_ids.resets,
            "scene": self._published_scene_data(),
            "placements": [message_to_ordereddict(m) for m in self._placements[-ANSWERS_KEPT:]],
            "placed": [{"block": b, "place": q, "slot": slot,
                        "placed_by": self._placed_by.get(b, "instructor"),
                        "pose": [list(v) for v in self.world.block_pose(b)]}
                       for b, (q, slot) in self.world.placed().items()],
        }

    def _published_scene_data(self) -> dict | None:
        """
        Return the published scene as JSON data, converted once per scene.

        A published message is not changed afterwards, and the scene is most of what is
        converted after every move (about 0.2 ms of it, issue 15).
        """
        if self._scene_data[0] is not self._scene_published:
            self._scene_data = (self._scene_published, None if self._scene_published is None
                                else message_to_ordereddict(self._scene_published))
        return self._scene_data[1]

    def _save(self) -> None:
        if self.store.path is None:
            return   # no session: the state lives in the node's fields only
        with self._state:
            rest = json_line(dict(self._world_part,
                                  owner=asdict(self.owner) if self.owner else None,
                                  demonstrated=list(self.demonstrated)))
            self.store.save_encoded(f'{{"answers":{self.answers.json()},{rest[1:]}')

    def _restore(self, saved: dict | None) -> None:
        """Carry on from a saved state (module docstring); a broken one is reported, not used."""
        if not saved:
            return
        try:
            self.scene_ids = SceneIds(saved["token"])
            self.scene_ids.resets = int(saved["resets"])
            self.answers = Answers(saved.get("answers"))
            self.owner = Ownership(**saved["owner"]) if saved.get("owner") else None
            self.demonstrated.extend(saved.get("demonstrated", []))
            if saved.get("scene"):
                msg = message_from_data(SceneMsg, saved["scene"], strict=False)
                self.world.load_scene(scene_from_msg(msg))
                for placed in saved["placed"]:
                    self.world.put_block(placed["block"], placed["place"], int(placed["slot"]),
                                         tuple(tuple(v) for v in placed["pose"]))
                    self._placed_by[placed["block"]] = placed["placed_by"]
                self._placements = [message_from_data(Placement, m, strict=False)
                                    for m in saved["placements"]]
                self._scene_published = msg
                self.scene_pub.publish(msg)
                self._shown_header = (self._placements[-1] if self._placements else msg).header
        except (KeyError, TypeError, ValueError) as err:
            self.health.report(ERROR, "world.json", f"could not restore the saved world "
                               f"({type(err).__name__}: {err}); starting empty")
            self.world.scene, self._placements, self._placed_by = None, [], {}
            self._scene_published = None
            self.owner, self.answers = None, Answers()
            self.scene_ids = SceneIds()   # a fresh token: the old one's count is unknown
            return
        with self._busy:
            self._remember_world()
        scene = self._scene_published.scene_id if self._scene_published else "none"
        self.get_logger().info(f"restored the saved world: scene {scene}, "
                               f"{len(self._placed_by)} blocks placed")

    # ---------------------------------------------------------------- ownership
    def _active_owner(self) -> Ownership | None:
        """Return the owning execution, ending an ownership whose lease has passed."""
        with self._state:
            owner = self.owner
            if owner is not None and time.time() - owner.since > self.p["execution_lease"]:
                self.owner = None
                self._save()
                self.health.report(WARN, owner.execution_id, f"{owner.execution_id} sent no "
                                   f"report within {self.p['execution_lease']:g} s; the world "
                                   "takes orders from anyone again")
            return self.owner

    def _on_execution(self, msg: ExecutionReport) -> None:
        # Another graph's report (in this namespace) never ends this world's ownership.
        if refused_foreign(self.health, self.p["session"], msg.session_id,
                           f"execution report {msg.execution_id[:40]}"):
            return
        with self._state:
            if self.owner is not None and msg.execution_id == self.owner.execution_id:
                self.owner = None
                self._save()

    def _on_demonstration(self, raw: bytes) -> None:
        try:   # one of more instances than the learner takes is not built, and ends nothing
            read = read_demonstration(raw, MAX_INSTANCES)
        except ValueError as err:    # DDS checks a type by its name only
            self.health.report(WARN, "", f"unreadable demonstration: {err}")
            return
        msg = read[0]
        # Another graph's demonstration never ends a demonstration in progress here.
        if refused_foreign(self.health, self.p["session"], msg.session_id,
                           f"demonstration {msg.demonstration_id[:40]}"):
            return
        with self._state:
            # Not saved for this alone: the history is latched, a restarted world hears it.
            if msg.scene_id and msg.scene_id not in self.demonstrated:
                self.demonstrated.append(msg.scene_id)

    def _demonstration_in_progress(self) -> str | None:
        """Return why a demonstration is in progress in the current scene, or None."""
        scene = self.world.scene
        shown = [b for b, who in self._placed_by.items()
                 if who == Placement.PLACED_BY_INSTRUCTOR]
        if scene is None or not shown or scene.scene_id in self.demonstrated:
            return None
        return (f"a demonstration is in progress in scene {scene.scene_id} (placed: "
                f"{', '.join(sorted(shown))}; no finish yet); reset after it is finished")

    def _refuse(self, level, subject: str, message: str, busy: bool) -> dict:
        self.health.report(level, subject, message)
        return {"success": False, "message": message, "busy": busy}

    # ---------------------------------------------------------------- reset
    def _scene_msg(self) -> SceneMsg:
        scene = self.world.scene
        poses = {b.id: self.world.block_pose(b.id) for b in scene.blocks}
        poses.update({q.id: (self.world.place_center(q.id),) for q in scene.places})
        msg = scene_to_msg(scene, poses)
        msg.header = Header(stamp=self.get_clock().now().to_msg(), frame_id="world")
        msg.session_id = self.p["session"]    # another graph's observer refuses it
        return msg

    def _reset(self, request, response):
        # another graph's (in this namespace): refused before anything, even its answer
        if why := refused_request(self.health, self.p["session"], request,
                                  "reset_scene request"):
            return ResetScene.Response(success=False, busy=False, message=why)
        if too_long := first_too_long([("request id", request.request_id),
                                       ("requester", request.requester)]):
            return message_from_data(ResetScene.Response,
                                     self._refuse(WARN, "reset", f"reset refused: {too_long}",
                                                  False))
        answer = self.answers.get("reset", request.request_id)
        if answer is None:
            with self._busy:
                answer = (self.answers.get("reset", request.request_id)
                          or self._reset_locked(request))
            with self._state:
                self.answers.put("reset", request.request_id, answer)
                self._save()
        return message_from_data(ResetScene.Response, answer, strict=False)

    def _reset_locked(self, request) -> dict:
        owner = self._active_owner()
        subject = request.request_id or request.requester or "reset"
        if owner is not None and request.requester != EXECUTOR:
            return self._refuse(WARN, subject, f"reset refused: {owner.busy()}", True)
        if request.requester == EXECUTOR and (why := self._demonstration_in_progress()):
            return self._refuse(WARN, subject, f"reset refused: {why}", True)
        try:
            if request.use_given_scene:
                scene = scene_from_msg(given_scene(request.scene))
            else:
                scene = scene_from_seed(self.rule, int(request.seed),
                                        scene_id=self.scene_ids.fresh(request.seed))
            self.world.load_scene(scene)
        except (ValueError, KeyError) as err:
            return self._refuse(WARN, request.scene.scene_id, f"scene refused: {err}", False)
        msg = self._scene_msg()
        self._scene_published, self._placements, self._placed_by = msg, [], {}
        with self._state:
            if request.requester == EXECUTOR and request.request_id:
                self.owner = Ownership(request.request_id, scene.scene_id, time.time())
        self._remember_world()
        self.scene_pub.publish(msg)
        self._publish_image(msg.header)
        self._publish_camera(msg.header)
        return {"success": True, "message": f"scene {scene.scene_id} loaded", "busy": False,
                "scene": self._published_scene_data()}

    # ---------------------------------------------------------------- moves
    def _place(self, request, response):
        answer = self._move("place", request)
        return message_from_data(PlaceBlock.Response, answer, strict=False)

    def _pick_place(self, goal_handle):
        """Serve one ``pick_place`` goal: phase feedback, cancel at the safe point."""
        goal = goal_handle.request

        def progress(phase: str) -> bool:
            goal_handle.publish_feedback(PickPlace.Feedback(
                phase=phase, block_id=goal.block_id, place_id=goal.place_id))
            return not (phase == PickPlace.Feedback.PHASE_GRASP
                        and goal_handle.is_cancel_requested)

        answer = self._move("pick_place", goal, progress)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif answer["success"]:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        answer = {k: v for k, v in answer.items() if k != "busy"}
        return message_from_data(PickPlace.Result, answer, strict=False)

    def _place_blocks(self, goal_handle):
        """Serve one ``place_blocks`` goal: its moves in order, each a ``pick_place`` goal's."""
        goal = goal_handle.request
        if why := refused_request(self.health, self.p["session"], goal, "place_blocks goal"):
            goal_handle.abort()     # another graph's: no move begun (as for a wrong count)
            return PlaceBlocks.Result(success=False, message=why)
        total = len(goal.block_ids)
        poses = (len(goal.pick_poses), len(goal.place_poses))
        if len(goal.place_ids) != total or poses not in ((0, 0), (total, total)):
            message = (f"place_blocks refused: {total} block ids, {len(goal.place_ids)} "
                       f"place ids, {poses[0]} pick and {poses[1]} place poses (one place "
                       f"per block; no poses, or one of each per block)")
            self.health.report(WARN, goal.request_id or "place_blocks", message)
            goal_handle.abort()
            return PlaceBlocks.Result(success=False, message=message)
        outcomes = []
        for index, (block_id, place_id) in enumerate(zip(goal.block_ids, goal.place_ids), 1):
            if goal_handle.is_cancel_requested:
                break
            step = {"index": index, "total": total, "block_id": block_id, "place_id": place_id}

            def progress(phase: str) -> bool:
                if goal.use_arm:   # by hand the phases pass at once: nothing to watch
                    goal_handle.publish_feedback(PlaceBlocks.Feedback(**step, phase=phase))
                return True        # the move under way is finished (cancel: between moves)

            move = PickPlace.Goal(
                block_id=block_id, place_id=place_id, placed_by=goal.placed_by,
                use_arm=goal.use_arm, scene_id=goal.scene_id, session_id=goal.session_id,
                request_id=f"{goal.request_id}/{block_id}" if goal.request_id else "")
            if goal.pick_poses:    # checked above: one pick and one place pose per move
                move.at_poses = True
                move.pick_pose, move.place_pose = (goal.pick_poses[index - 1],
                                                   goal.place_poses[index - 1])
            # The last move parks the arm before its picture is taken.
            answer = self._move("pick_place", move, progress, park=index == total)
            outcome = MoveOutcome(
                block_id=block_id, place_id=place_id, success=answer["success"],
                moved=answer.get("moved", False), message=answer["message"],
                placement=message_from_data(Placement, answer.get("placement", {}), strict=False),
                rests_on=answer.get("rests_on", ""))
            outcomes.append(outcome)
            goal_handle.publish_feedback(PlaceBlocks.Feedback(**step, phase="done",
                                                              outcome=outcome))
        if goal.use_arm:   # parked already, unless cut short or its last move was refused
            self._park()
        placed = sum(o.success for o in outcomes)
        success = placed == total
        message = (f"{placed}/{total} blocks placed"
                   + (f"; canceled after {len(outcomes)} moves" if len(outcomes) < total
                      else ""))
        if len(outcomes) < total:       # canceled before its end
            goal_handle.canceled()
        elif success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return PlaceBlocks.Result(success=success, message=message, moves=outcomes)

    def _park(self) -> None:
        """Park the arm if a series of moves left it out; then picture the table again."""
        with self._busy:
            if self._shown_header is not None and self.world.park_arm():
                self._publish_image(self._shown_header)

    def _move(self, kind: str, request, progress=None, park: bool = True) -> dict:
        """
        Carry out a PlaceBlock request or PickPlace goal, or refuse it: the answer's fields.

        The answer's placement is the one published on ``placements`` (none when the move
        was refused or stopped before the grasp, which publishes nothing). With the arm,
        ``park`` (a move on its own, or the last of a ``place_blocks`` goal) parks it
        before the move's picture is taken (:meth:`TabletopWorld.place_block`).
        """
        too_long = first_too_long([("request id", request.request_id),
                                   ("scene id", request.scene_id),
                                   ("block id", request.block_id),
                                   ("place id", request.place_id),
                                   ("placed by", request.placed_by),
                                   # a PickPlace goal names no requester
                                   ("requester", getattr(request, "requester", ""))])
        if too_long:       # refused before anything (an answer, a record) keeps it
            return self._refuse(WARN, kind, f"{kind} refused: {too_long}", False)
        what = "pick_place goal" if kind == "pick_place" else "place_block request"
        if why := refused_request(self.health, self.p["session"], request, what):
            return {"success": False, "message": why, "busy": False}   # nor its answer kept
        answer = self.answers.get(kind, request.request_id)
        if answer is not None:
            return answer
        with self._busy:
            # Checked again: a retry may have waited here while its first try ran.
            answer = (self.answers.get(kind, request.request_id)
                      or self._move_locked(kind, request, progress, park))
            self._remember_world()
        with self._state:
            self.answers.put(kind, request.request_id, answer)
            self._save()
        return answer

    def _move_locked(self, kind: str, request, progress, park: bool) -> dict:
        scene = self.world.scene
        what = f"{kind} {request.block_id} on {request.place_id}"   # ids bounded in _move
        if scene is None:
            return self._refuse(WARN, what, "no scene loaded; call reset_scene first", False)
        if request.scene_id and request.scene_id != scene.scene_id:
            return self._refuse(WARN, what, f"{what} refused: meant for scene "
                                f"{request.scene_id}, the world shows {scene.scene_id}", False)
        owner = self._active_owner()
        if owner is not None and not owner.owns(kind, request):
            return self._refuse(WARN, what, f"{what} refused: {owner.busy()}", True)
        self._last_placement = Placement()
        try:
            if (on := self.world.placed_on(request.block_id)) is not None:
                return self._refuse(WARN, what, f"{request.block_id} is already on {on}; "
                                    "reset the scene to place it again", False)
            poses = move_poses(request)
            self._moving = True      # camera frames at camera_rate meanwhile
            try:
                result = self.world.place_block(request.block_id, request.place_id,
                                                request.placed_by or "instructor",
                                                request.use_arm, progress, park, poses)
            finally:
                self._moving = False
        except (KeyError, ValueError) as err:
            return self._refuse(WARN, what, str(err).strip("'\""), False)
        if result.success:
            self._placed_by[result.block_id] = result.placed_by
        moved = not result.canceled and result.steps > 0
        return {"success": result.success, "message": result.message, "busy": False,
                "moved": moved, "placement": message_to_ordereddict(self._last_placement),
                "rests_on": (self.world.location_of(result.block_id) or "") if moved else ""}

    def _on_placement(self, result) -> None:
        msg = Placement(header=Header(stamp=self.get_clock().now().to_msg(), frame_id="world"),
                        scene_id=self.world.scene.scene_id, block_id=result.block_id,
                        place_id=result.place_id, placed_by=result.placed_by,
                        success=result.success, message=result.message,
                        final_pose=pose_msg(*result.final_pose),
                        session_id=self.p["session"])
        self._last_placement = msg
        self._placements.append(msg)
        self.placement_pub.publish(msg)
        self._publish_image(msg.header)
        self._publish_camera(msg.header)

    def _on_placements_matched(self, status) -> None:
        # Placements are events (not latched): a reader that connects late (a restarted
        # observer, or every reader of a restarted world) is sent those of this scene. The
        # readers already connected get them twice: same messages, same stamps.
        if status.current_count_change > 0:
            for msg in list(self._placements):
                self.placement_pub.publish(msg)

    # ---------------------------------------------------------------- pictures
    def _on_image_matched(self, status) -> None:
        if status.current_count_change > 0 and self._shown_header is not None:
            with self._busy:
                self._publish_image(self._shown_header)

    def _publish_image(self, header: Header) -> None:
        """
        Publish the table seen from the top camera, stamped like what it shows.

        What it shows is a scene or a placement.
        """
        self._shown_header = header
        w, h = self.p["image_width"], self.p["image_height"]
        if w <= 0 or h <= 0 or self.image_pub.get_subscription_count() == 0:
            return
        rgb = self.world.render("top", w, h)
        self.image_pub.publish(Image(header=header, height=h, width=w, encoding="rgb8",
                                     is_bigendian=0, step=3 * w, data=rgb.tobytes()))

    # ---------------------------------------------------------------- the camera
    def _start_camera(self) -> None:
        self._camera_name = f"{self.world.renderer} renderer, {self.p['camera_noise']} noise"
        self._moving = False
        self._next_motion_frame = 0.0
        self._camera_header: Header | None = None     # what the newest settled frame shows
        self._camera_sent: Header | None = None       # what the newest frame sent shows
        self.camera_pubs = [
            self.create_publisher(msg_type, topic.name, profile(topic),
                                  event_callbacks=PublisherEventCallbacks(
                                      matched=self._on_camera_matched))
            for msg_type, topic in ((Image, graph.CAMERA_IMAGE), (Image, graph.CAMERA_DEPTH),
                                    (CameraInfo, graph.CAMERA_INFO))]
        self.mount_pub = self.create_publisher(TransformStamped, graph.CAMERA_MOUNT.name,
                                               profile(graph.CAMERA_MOUNT))
        camera = self.world.camera     # the nominal calibration: what CameraInfo says
        self.mount_pub.publish(mount_msg(camera.pose(), self.get_clock().now().to_msg(),
                                         camera.frame_id))
        if self.p["camera_rate"] > 0:
            self.world.after_each_step(self._after_step)

    def _camera_read(self) -> bool:
        """Whether anyone reads the camera's images (else nothing is rendered)."""
        return any(pub.get_subscription_count() for pub in self.camera_pubs[:2])

    def _publish_camera(self, header: Header, settled: bool = True) -> None:
        """
        Publish the camera's frame of what the world shows now, stamped like ``header``.

        A settled frame (after a load or a placement) is the one sent to late joiners.
        Rendered in the world's thread.
        """
        if settled:
            self._camera_header = header
        if self.world.scene is None or not self._camera_read():
            return
        self.world.call(self._render_camera, header)

    def _render_camera(self, header: Header) -> None:
        frame = self.world.camera_frame()
        camera = self.world.camera
        stamped = Header(stamp=header.stamp, frame_id=camera.frame_id)
        msgs = (image_msg(frame.rgb, stamped), depth_msg(frame.depth, stamped),
                camera_info_msg(camera.camera_info_fields(), stamped))
        self._camera_sent = header
        for pub, msg in zip(self.camera_pubs, msgs):
            pub.publish(msg)

    def _on_camera_matched(self, status) -> None:
        # The stream is transient_local (see pbd_tools.graph, "sensor"): a reader that
        # connects gets the newest frames from the writers' histories, sent by DDS once
        # both sides have matched. Only a frame never rendered (the scene changed while
        # nobody read the camera) is rendered now, into those histories. While a block
        # moves, the motion's next frame comes within 1 / camera_rate seconds.
        if status.current_count_change <= 0 or self._camera_header is None or self._moving:
            return
        if self._camera_sent is not self._camera_header:
            with self._busy:
                self._publish_camera(self._camera_header)

    def _after_step(self) -> None:
        """After each physics step (in the world's thread): while a block moves, a frame."""
        now = time.monotonic()
        if self._moving and now >= self._next_motion_frame and self._camera_read():
            self._next_motion_frame = now + 1.0 / self.p["camera_rate"]
            self._publish_camera(Header(stamp=self.get_clock().now().to_msg()), settled=False)

    def close(self) -> None:
        self.pick_place.destroy()
        with self._busy:
            self.world.close()
        self.world.shutdown()


def main(args=None) -> int:
    # Two threads: one moves the arm for a goal, the other takes its cancel request.
    return spin_node(WorldNode, args, threads=2)


if __name__ == "__main__":
    sys.exit(main())
