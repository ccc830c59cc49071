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

Parameters
----------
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
    refused with a WARN (:mod:`.saved_state`) and never demonstrated from.

Restart: with ``session`` set, ``observer.json`` holds the current scene (as received,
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
import zlib

import numpy as np
from rclpy.node import Node
from std_msgs.msg import Header

from pbd_learner.nodes.schema_msgs import schema_to_msg
from pbd_learner.schema import FeatureSchema
from pbd_msgs.msg import (Demonstration, FeatureSchema as FeatureSchemaMsg, Instance, Placement,
                          Scene as SceneMsg)
from pbd_msgs.srv import FinishDemonstration
from pbd_tools import graph
from pbd_tools.bounded import first_too_long
from pbd_tools.health import ERROR, Health, OK, WARN
from pbd_tools.message_data import message_from_data, message_to_ordereddict
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile
from pbd_tools.session_folders import RecordLog, state_file, StateFile
from pbd_tools.spin import spin_node

from .saved_state import refused_foreign, session_param
from .scene_msgs import received_scene
from ..errors import misread
from ..matching_task import ATTRIBUTES, BLOCK_VALUES, FEATURE_NAMES, instances, PLACE_VALUES
from ..scene_ids import stable_scene_id

PARAMETERS = (
    Param("misread_rate", 0.0, "read each attribute value wrongly with this probability",
          read_only=True, minimum=0.0, maximum=1.0),
    Param("seed", 0, "seeds the misreadings", read_only=True, minimum=0),
    session_param("observer"),
)
ANSWERS_KEPT = 256


def matching_schema() -> FeatureSchema:
    """Return the schema of the matching task's demonstrations (what the observer declares)."""
    domains = ([BLOCK_VALUES[a] for a in ATTRIBUTES] + [PLACE_VALUES[a] for a in ATTRIBUTES])
    return FeatureSchema.make(FEATURE_NAMES, domains, one_positive_per_block=True)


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
        schema = schema_to_msg(matching_schema())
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
        answer = self.answers.get(request.request_id) if request.request_id else None
        if answer is not None:   # a retry: the first answer, nothing published again
            return message_from_data(FinishDemonstration.Response, answer, strict=False)
        response = self._finish_new(request, response)
        if not response.success:   # every refusal is on /pbd/status, not only in the answer
            self.health.report(WARN, self.scene.scene_id if self.scene else "finish",
                               f"finish refused: {response.message}")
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
        if len(missing) == len(self.scene.blocks):
            response.success, response.message = False, "no block has been placed yet"
            return response
        if missing:
            response.success = False
            response.message = ("place every block before finishing; not placed: "
                                f"{', '.join(missing)}")
            return response
        stable = zlib.crc32(stable_scene_id(scene_id).encode())   # the same in every run
        seen = misread(self.scene, np.random.default_rng([self.p["seed"], stable]),
                       self.p["misread_rate"])
        msg = Demonstration(
            header=Header(stamp=self.get_clock().now().to_msg()),
            demonstration_id=f"demo-{scene_id}", scene_id=scene_id,
            instructor=request.instructor or "human", feature_names=list(FEATURE_NAMES),
            session_id=self.p["session"],
            instances=[Instance(block_id=b, place_id=q, values=values, label=label)
                       for b, q, values, label in instances(seen, self.assignment)])
        self.demonstrations = (self.demonstrations + [msg])[-graph.DEMONSTRATIONS.depth:]
        if self.demo_store.path is not None:
            self.demo_store.append(message_to_ordereddict(msg))
        self.demo_pub.publish(msg)
        self.finished.add(scene_id)
        response.success, response.demonstration_id = True, msg.demonstration_id
        response.message = (f"demonstration {msg.demonstration_id}: {len(msg.instances)} "
                            f"instances from {len(self.assignment)} placements")
        if request.request_id:
            self.answers[request.request_id] = message_to_ordereddict(response)
            for old in list(self.answers)[:-ANSWERS_KEPT]:
                del self.answers[old]
        self._save()
        self.health.report(OK, msg.demonstration_id, response.message)
        return response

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


def main(args=None) -> int:
    return spin_node(ObserverNode, args)


if __name__ == "__main__":
    sys.exit(main())
