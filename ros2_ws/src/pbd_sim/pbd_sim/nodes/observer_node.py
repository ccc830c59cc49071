"""
The observer node: watches the instructor and publishes finished demonstrations.

It follows the latched ``scene`` and every ``placements`` event. When the instructor
calls ``~/finish`` (the paper's finish button) it turns the scene and the instructor's
placements into one ``Demonstration``: for every block one positive instance (the place
it was put on) and one negative per other place, each with all 30 feature values. The
demonstrations are latched as a history, so a learner that restarts is re-sent them.
Robot placements are not demonstrations and are ignored.

On start it declares, latched on ``schema``, what its demonstrations look like
(:func:`matching_schema`): the feature names, the two values each may take (the matching
task's attribute domains; a misread value is still one of them) and one positive instance
per block. The learner checks every demonstration against it.

With ``source`` "camera" (launch ``observer:=camera``) the scene's blocks and places, their
attributes and which block ended on which place come from what the camera saw (the
perception node's ``detections``), not from the world: :mod:`pbd_sim.perception.seen_demonstration`
builds the demonstration (its docstring says how each detection is joined to its object,
by the table's layout and then by position, tracking id and look, and where the readings
come from). Only the scene's non-visual sensors are read from the scene message: the
object ids in their layout order and the redundant features f1..f10, which have no look.
The placements are heard only as events (when a block moved, and how many did): Finish
is built from the latest good camera frame stamped at or after the last placement. While
there is none (the perception node restarting, frames dropped) Finish answers busy, which
the instructor retries, for at most ``frame_wait`` seconds from the first such answer to
that request id (calls without one: to that placement); then it refuses with the reason,
and a new press waits again. A block seen on no place, on two, or not seen at all
refuses the Finish with the camera's reading of it; a demonstration whose objects were
followed with a doubt (two look-alike blocks moved unseen) is published with a WARN.
The declared schema then names the perceived features (``perceived_features``) and every
demonstration carries the score of each reading (``Demonstration.scores``).

Parameters
----------
source : str, default "truth"
    Where the demonstrations come from: "truth" (the world's scene and placements, the
    reference) or "camera" (what the camera saw; the launch files' ``observer``).
frame_wait : float, default 10.0
    Seconds a Finish waits (answering busy) for a camera frame newer than the last
    placement before it refuses (``source`` "camera" only).
misread_rate : float, default 0.0
    Read each attribute value of each object wrongly with this probability (a
    camera-based observer's noise, :func:`pbd_sim.errors.misread`); 0 reads the scene as
    the world has it.
seed : int, default 0
    Seeds the misreadings (with the scene id, less the world's run token: the same scene
    is misread the same way in every run).
session : str, default ""
    Keep the observer's state in this session (:mod:`pbd_tools.session_folders`) and carry on
    from it on start; "" keeps it in memory only. Its demonstrations name it; a scene or
    placement that names another session (another graph's world in this namespace) is
    refused with a WARN (:mod:`.saved_state`) and never demonstrated from, and so is a
    ``finish`` request that names another (:func:`pbd_tools.health.refused_request`).

Restart: with ``source`` "camera", what the camera saw is not saved: a restarted observer
joins the frames it gets to the scene's objects again by the layout, so a block moved
before the restart and not found in its home slot is reported as never seen. With
``session`` set, ``observer.json`` holds the current scene (as received,
with its stamp), the instructor's placements seen in it, the scenes already demonstrated
and the answers to ``finish`` calls with a request id; ``observer-demonstrations.jsonl``
the demonstrations published (the latched history, sent again on start; one line added
per demonstration; a session saved before that has ``observer-demonstrations.json``,
which is carried over on start). So a person's
half-finished demonstration carries on after a restart, and a ``finish`` retried with the
same ``request_id`` gets the same demonstration id back and publishes nothing new.

"""
from __future__ import annotations

import sys
import time
import zlib

from geometry_msgs.msg import TransformStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header

from pbd_learner.nodes.schema_msgs import schema_to_msg
from pbd_learner.schema import FeatureSchema
from pbd_msgs.msg import (Demonstration, Detections, FeatureSchema as FeatureSchemaMsg,
                          Instance, Placement, ReadingScores, Scene as SceneMsg)
from pbd_msgs.srv import FinishDemonstration
from pbd_tools import graph
from pbd_tools.bounded import DETECTIONS_MAX, first_too_long, ID_CHARS
from pbd_tools.health import ERROR, Health, OK, refused_foreign, refused_request, WARN
from pbd_tools.message_data import message_from_data, message_to_ordereddict
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile, subscribe_stream
from pbd_tools.session_folders import RecordLog, state_file, StateFile
from pbd_tools.spin import spin_node

from .camera_msgs import mount_matrix
from .perception_node import calibration_from, seen_object
from .saved_state import session_param
from .scene_msgs import received_scene
from ..errors import misread
from ..matching_task import ATTRIBUTES, BLOCK_VALUES, FEATURE_NAMES, instances, PLACE_VALUES
from ..perception import Calibration
from ..perception.seen_demonstration import (PERCEIVED_FEATURES, SceneIdentities,
                                             sensor_readings)
from ..scene_ids import stable_scene_id

SOURCES = ("truth", "camera")
PARAMETERS = (
    Param("source", "truth", "where demonstrations come from: the world's truth or the camera",
          read_only=True, choices=SOURCES),
    Param("frame_wait", 10.0, "seconds a Finish waits for a camera frame newer than the last "
          "placement", read_only=True, minimum=0.0),
    Param("misread_rate", 0.0, "read each attribute value wrongly with this probability",
          read_only=True, minimum=0.0, maximum=1.0),
    Param("seed", 0, "seeds the misreadings", read_only=True, minimum=0),
    session_param("observer"),
)
ANSWERS_KEPT = 256
SCORES_MAX = 64      # Demonstration.scores holds at most this many objects


def matching_schema(source: str = "truth") -> FeatureSchema:
    """
    Return the schema of the matching task's demonstrations (what the observer declares).

    With ``source`` "camera" it names the perceived features (the rest are sensed).
    """
    domains = ([BLOCK_VALUES[a] for a in ATTRIBUTES] + [PLACE_VALUES[a] for a in ATTRIBUTES])
    return FeatureSchema.make(FEATURE_NAMES, domains, one_positive_per_block=True,
                              perceived=PERCEIVED_FEATURES if source == "camera" else ())


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class ObserverNode(Node):

    def __init__(self, **kwargs):
        super().__init__("observer", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.scene = None
        self.scene_msg: SceneMsg | None = None   # as received, for the state file
        self.scene_stamp = -1
        self.placements: dict[str, Placement] = {}   # block id -> its last placement
        self.finished: set[str] = set()
        # Placements can overtake their scene (two topics are not ordered with each
        # other); they wait here until the scene arrives.
        self.pending: dict[str, list[Placement]] = {}
        self.demo_pub = self.create_publisher(Demonstration, graph.DEMONSTRATIONS.name,
                                              profile(graph.DEMONSTRATIONS))
        self.create_subscription(SceneMsg, graph.SCENE.name, self._on_scene, profile(graph.SCENE))
        self.create_subscription(Placement, graph.PLACEMENTS.name, self._on_placement,
                                 profile(graph.PLACEMENTS))
        self.create_service(FinishDemonstration, graph.OBSERVER_FINISH.private_name, self._finish)
        self.health = Health(self)
        self.schema_pub = self.create_publisher(FeatureSchemaMsg, graph.SCHEMA.name,
                                                profile(graph.SCHEMA))
        schema = schema_to_msg(matching_schema(self.p["source"]))
        schema.header = Header(stamp=self.get_clock().now().to_msg())
        self.schema_pub.publish(schema)
        self.health.report(OK, schema.schema_id, f"declared schema {schema.schema_id}: "
                           f"{len(schema.feature_names)} features, one positive per block")
        self.answers: dict[str, dict] = {}    # finish request id -> its answer (insertion order)
        self.demonstrations: list[Demonstration] = []   # published, the latched history
        self.store = StateFile(state_file(self.p["session"], "observer.json"))
        self.demo_store = RecordLog(state_file(self.p["session"],
                                               "observer-demonstrations.jsonl"),
                                    graph.DEMONSTRATIONS.depth)
        self.camera = CameraView(self) if self.p["source"] == "camera" else None
        self._restore(self.store.load(), self.demo_store.load() or self._saved_before())

    # ---------------------------------------------------------------- state file
    def _save(self) -> None:
        if self.store.path is None:
            return   # no session: the state lives in the node's fields only
        self.store.save({
            "scene": message_to_ordereddict(self.scene_msg) if self.scene is not None else None,
            "placements": [message_to_ordereddict(m) for m in self.placements.values()],
            "finished": sorted(self.finished), "answers": list(self.answers.items())})

    def _saved_before(self) -> list[dict]:
        """Return the demonstrations of a session saved before the append-only file."""
        old = StateFile(state_file(self.p["session"], "observer-demonstrations.json"))
        demos = (old.load() or {}).get("demonstrations", [])
        for data in demos:
            self.demo_store.append(data)
        if old.path is not None:
            old.path.unlink(missing_ok=True)   # carried over: one home for them
        return demos

    def _restore(self, saved: dict | None, demos: list[dict]) -> None:
        """Carry on from a saved state (module docstring); a broken one is reported."""
        try:
            for data in demos:
                self.demonstrations.append(message_from_data(Demonstration, data, strict=False))
                self.demo_pub.publish(self.demonstrations[-1])
            if not saved:
                return
            self.finished = set(saved["finished"])
            self.answers = dict(saved["answers"])
            if saved["scene"] is not None:
                self._on_scene(message_from_data(SceneMsg, saved["scene"], strict=False),
                               save=False)
                for data in saved["placements"]:
                    self._on_placement(message_from_data(Placement, data, strict=False),
                                       save=False)
        except (KeyError, TypeError, ValueError) as err:
            self.health.report(ERROR, "observer.json", "could not restore the saved observer "
                               f"({type(err).__name__}: {err}); starting empty")
            self.scene, self.scene_stamp, self.placements = None, -1, {}
            return
        self.get_logger().info(
            f"restored the saved observer: scene {self.scene.scene_id if self.scene else '-'}"
            f", {len(self.placements)} placements, {len(self.demonstrations)} demonstrations")

    def _foreign(self, msg, what: str) -> bool:
        """Report (WARN) and return True when ``msg`` names another teaching session."""
        return refused_foreign(self.health, self.p["session"], msg.session_id, what)

    def _on_scene(self, msg: SceneMsg, save: bool = True) -> None:
        if self._foreign(msg, f"scene {msg.scene_id[:40]}"):
            return      # another graph's world, in this namespace: never demonstrated in
        scene = received_scene(msg, self.get_logger())
        if scene is None:
            return
        # Every scene message is a (re)load: all blocks are back home. Placements stamped
        # after it were made in it, even if they overtook it on the way here.
        loaded = _stamp(msg.header)
        keep = [p for p in self.pending.pop(scene.scene_id, [])
                + (list(self.placements.values())
                   if self.scene is not None and scene.scene_id == self.scene.scene_id else [])
                if _stamp(p.header) > loaded]
        if self.camera is not None and (self.scene is None or loaded != self.scene_stamp
                                        or scene.scene_id != self.scene.scene_id):
            self.camera.new_scene(scene, loaded)
        self.scene, self.scene_stamp, self.placements = scene, loaded, {}
        self.scene_msg = msg
        self.pending.clear()
        for placement in sorted(keep, key=lambda p: _stamp(p.header)):
            self._on_placement(placement, save=False)
        if save:
            self._save()

    def _on_placement(self, msg: Placement, save: bool = True) -> None:
        if msg.placed_by != Placement.PLACED_BY_INSTRUCTOR:
            return
        if self._foreign(msg, f"placement of {msg.block_id[:40]} in {msg.scene_id[:40]}"):
            return      # another graph's instructor's: never counted as this one's
        if self.scene is None or msg.scene_id != self.scene.scene_id:
            self.pending.setdefault(msg.scene_id, []).append(msg)
            return
        if _stamp(msg.header) <= self.scene_stamp:
            return  # made before the scene was last reloaded
        if msg.success:
            self.placements[msg.block_id] = msg
        else:
            # A failed move leaves the block wherever the physics put it: not a placement.
            self.placements.pop(msg.block_id, None)
        if save:
            self._save()

    @property
    def assignment(self) -> dict[str, str]:
        """Block id -> the place the instructor put it on, in the current scene."""
        return {b: p.place_id for b, p in self.placements.items()}

    def _finish(self, request, response):
        # another graph's (in this namespace): refused before anything, even its answer
        if why := refused_request(self.health, self.p["session"], request, "finish request"):
            response.success, response.busy, response.message = False, False, why
            return response
        answer = self.answers.get(request.request_id) if request.request_id else None
        if answer is not None:   # a retry: the first answer, nothing published again
            return message_from_data(FinishDemonstration.Response, answer, strict=False)
        response = self._finish_new(request, response)
        if not response.success:   # every refusal is on /pbd/status, not only in the answer
            # busy (try again: the camera's frame or the world's messages are on their way)
            # is the protocol at work, not a fault: OK, so a quiet launch stays quiet
            self.health.report(OK if response.busy else WARN,
                               self.scene.scene_id if self.scene else "finish",
                               f"finish {'waits' if response.busy else 'refused'}: "
                               f"{response.message}")
        return response

    def _finish_new(self, request, response):
        too_long = first_too_long([("instructor", request.instructor),
                                   ("request id", request.request_id),
                                   ("scene id", request.scene_id)])
        if too_long:
            response.success, response.message = False, too_long
            return response
        behind = self._behind(request)
        if behind:
            response.success, response.busy, response.message = False, True, behind
            return response
        if self.scene is None:
            response.success, response.message = False, "no scene to demonstrate in yet"
            return response
        scene_id = self.scene.scene_id
        if scene_id in self.finished:
            response.success = False
            response.message = f"scene {scene_id} was already demonstrated; reset the scene first"
            return response
        missing = [b.id for b in self.scene.blocks if b.id not in self.assignment]
        if self.camera is not None:
            missing = []     # where the blocks are is the camera's to say
        elif len(missing) == len(self.scene.blocks):
            response.success, response.message = False, "no block has been placed yet"
            return response
        if missing:
            response.success = False
            response.message = ("place every block before finishing; not placed: "
                                f"{', '.join(missing)}")
            return response
        if self.camera is not None:
            seen, assignment, scores, why, busy = self.camera.demonstration(
                self._last_placed(), request.request_id)
            if why:
                response.success, response.busy, response.message = False, busy, why
                return response
        else:
            seen, assignment, scores = self.scene, self.assignment, []
        stable = zlib.crc32(stable_scene_id(scene_id).encode())   # the same in every run
        seen = misread(seen, np.random.default_rng([self.p["seed"], stable]),
                       self.p["misread_rate"])
        msg = Demonstration(
            header=Header(stamp=self.get_clock().now().to_msg()),
            demonstration_id=f"demo-{scene_id}", scene_id=scene_id,
            instructor=request.instructor or "human", feature_names=list(FEATURE_NAMES),
            session_id=self.p["session"], scores=scores,
            instances=[Instance(block_id=b, place_id=q, values=values, label=label)
                       for b, q, values, label in instances(seen, assignment)])
        self.demonstrations = (self.demonstrations + [msg])[-graph.DEMONSTRATIONS.depth:]
        if self.demo_store.path is not None:
            self.demo_store.append(message_to_ordereddict(msg))
        self.demo_pub.publish(msg)
        self.finished.add(scene_id)
        response.success, response.demonstration_id = True, msg.demonstration_id
        response.message = (f"demonstration {msg.demonstration_id}: {len(msg.instances)} "
                            f"instances from {len(assignment)} placements"
                            + (" seen by the camera" if self.camera is not None else ""))
        if request.request_id:
            self.answers[request.request_id] = message_to_ordereddict(response)
            for old in list(self.answers)[:-ANSWERS_KEPT]:
                del self.answers[old]
        self._save()
        self.health.report(OK, msg.demonstration_id, response.message)
        return response

    def _last_placed(self) -> int:
        """Return the stamp (ns) of the instructor's last placement in this scene (-1: none)."""
        return max((_stamp(p.header) for p in self.placements.values()), default=-1)

    def _behind(self, request) -> str:
        """
        Say how the observer lags behind what the caller did ("" when it does not).

        The caller names its scene and counts its placements; the world's scene and
        placement messages reach a restarted observer only once DDS discovery between the
        two is complete, which can take seconds after the caller's calls succeeded.
        """
        seen = "no scene" if self.scene is None else f"scene {self.scene.scene_id}"
        if request.scene_id and (self.scene is None or self.scene.scene_id != request.scene_id):
            return (f"the observer has not heard of scene {request.scene_id} from the world "
                    f"yet (it has {seen}); try again")
        if len(self.assignment) < request.placements:
            return (f"the observer has heard of {len(self.assignment)} of the "
                    f"{request.placements} placements in {seen} so far; try again")
        return ""


class CameraView:
    """
    What the camera saw of the current scene, for ``source`` "camera" (module docstring).

    Follows ``detections`` (and the calibration, ``camera/camera_info`` and the latched
    ``camera/mount``) into a :class:`SceneIdentities` of the current scene. Frames that come
    before their scene message are kept (the last :data:`EARLY_FRAMES`) and joined when it
    comes.
    """

    EARLY_FRAMES = 16
    WAITS_KEPT = 64

    def __init__(self, node: Node):
        self.node = node
        self.follow: SceneIdentities | None = None
        self.scene_stamp = -1
        self.last_frame = -1            # stamp (ns) of the newest frame joined in this scene
        self.early: list[tuple[int, list]] = []     # (stamp, frame) not joined yet
        self.info: CameraInfo | None = None
        self.mount = None
        self.calibration: Calibration | None = None
        self.waiting: dict[tuple, float] = {}   # (request id, placement stamp) -> first busy
        node.create_subscription(Detections, graph.DETECTIONS.name, self._on_detections,
                                 profile(graph.DETECTIONS))
        subscribe_stream(node, CameraInfo, graph.CAMERA_INFO, self._on_info)
        node.create_subscription(TransformStamped, graph.CAMERA_MOUNT.name, self._on_mount,
                                 profile(graph.CAMERA_MOUNT))

    # ---------------------------------------------------------------- calibration
    def _on_info(self, msg: CameraInfo) -> None:
        if self.info is None or list(msg.k) != list(self.info.k) or \
                (msg.width, msg.height) != (self.info.width, self.info.height):
            self._calibrate(msg, self.mount)

    def _on_mount(self, msg: TransformStamped) -> None:
        try:
            self._calibrate(self.info, mount_matrix(msg))
        except ValueError as err:
            self.node.health.report(WARN, "camera mount", f"camera mount refused: {err}")

    def _calibrate(self, info, mount) -> None:
        self.info, self.mount = info, mount
        if info is None or mount is None:
            return
        try:
            self.calibration = calibration_from(info, mount)
        except ValueError as err:
            self.node.health.report(WARN, "camera_info", f"calibration refused: {err}")

    # ---------------------------------------------------------------- frames
    def new_scene(self, scene, stamp: int) -> None:
        """Start following a (re)loaded scene; join the frames of it that came early."""
        self.follow = SceneIdentities(sensor_readings(scene))
        self.scene_stamp, self.last_frame = stamp, -1
        self.waiting.clear()
        early, self.early = self.early, []
        for frame_stamp, frame in sorted(early, key=lambda e: e[0]):
            self._join(frame_stamp, frame)

    def _on_detections(self, msg: Detections) -> None:
        stamp = _stamp(msg.header)
        try:
            frame = [(det.id[:ID_CHARS], seen_object(det))
                     for det in msg.detections[:DETECTIONS_MAX]]
        except ValueError as err:
            self.node.health.report(WARN, "detections", f"camera frame refused: {err}; "
                                    "keeping the last good one")
            return
        if self.follow is None or stamp < self.scene_stamp:
            self.early = (self.early + [(stamp, frame)])[-self.EARLY_FRAMES:]
            return
        self._join(stamp, frame)

    def _join(self, stamp: int, frame) -> None:
        if stamp < self.scene_stamp:
            return        # a frame of the scene before this one
        if stamp <= self.last_frame:
            return        # the same frame again (a late joiner's), or one overtaken
        self.follow.update(frame)
        self.last_frame = stamp

    # ---------------------------------------------------------------- finish
    def demonstration(self, placed: int, press: str = ""):
        """
        Return (scene, assignment, scores, refusal, busy) of the demonstration seen now.

        ``placed``: the last placement's stamp; a refusal ("" for none) says why not.
        ``press``: the finish's request id (its retries share one wait; "" for a call
        without one: the calls of one placement share it until it refuses).
        """
        wait = self.node.p["frame_wait"]
        if self.last_frame < placed or self.calibration is None:
            now = time.monotonic()
            key = (press, placed)
            began = self.waiting.setdefault(key, now)
            while len(self.waiting) > self.WAITS_KEPT:
                self.waiting.pop(next(iter(self.waiting)))
            what = ("no camera calibration yet" if self.calibration is None else
                    "no camera frame newer than the last placement yet"
                    + (" (none of this scene)" if self.last_frame < 0 else ""))
            if now - began < wait:
                return None, None, [], f"{what}; try again", True
            del self.waiting[key]     # the next press waits again
            return None, None, [], (f"{what} after waiting {wait:g} s (frame_wait): is the "
                                    "perception node running?"), False
        seen = self.follow.demonstration(self.calibration)
        if not seen.complete:
            return None, None, [], ("the camera does not see a whole demonstration: "
                                    + "; ".join(seen.status)), False
        if seen.status:
            self.node.health.report(WARN, seen.scene.scene_id, "demonstration seen with a "
                                    "doubt: " + "; ".join(seen.status))
        scores = [ReadingScores(object_id=oid, attributes=list(values),
                                scores=[float(v) for v in values.values()])
                  for oid, values in list(seen.scores.items())[:SCORES_MAX]]
        return seen.scene, seen.assignment, scores, "", False


def main(args=None) -> int:
    return spin_node(ObserverNode, args)


if __name__ == "__main__":
    sys.exit(main())
