"""
The proposer node: the robot asks for the demonstration it needs (active teaching).

After every new model it samples a pool of scenes the world can produce, and proposes the
one whose demonstration is expected to leave the fewest of the still-consistent subsets
(the model's subset and its ``alternatives``) alive -- the split that tells the candidates
apart best (:func:`pbd_sim.active_teaching.propose_scene`). The proposal is latched on
``proposal`` with the scene id ``proposal-<token>-<n>`` (token: six random characters
drawn when the process starts, as in the world's scene ids, so a restarted proposer never
reuses an id for another scene; n: the model's demonstration count, three digits), so the
scripted instructor knows which proposal answers which model (:func:`proposal_count`);
it follows it
with ``follow_proposals:=true``, a person sees it with ``pbd echo /pbd/proposal --once`` or in
the teaching console. With a single candidate the
proposal is simply the pool's first scene. A model with an open feature question
(``open_question_id``) is not the last for its demonstration: the proposal waits for
the model after the answer, whose candidates the answer has narrowed (one proposal per
demonstration, as in the experiments).

It scores on what the learner learns from: it follows the learner's ``history``
(latched), so a demonstration or a placement taken back (retracted, or answered
"mistake") leaves its data as it leaves the learner's
(:class:`.learned_demonstrations.LearnedDemonstrations`, which also bounds what a long
session keeps in memory).

It survives any input: it takes the demonstrations the learner takes, checked the same
way against the observer's declared ``schema`` (:class:`pbd_learner.schema.Intake`: held
until a schema is declared, refused when they break it, or have more than ``max_instances``
instances), and reports (WARN) what it leaves out; a model it cannot propose for (one
naming features its demonstrations lack) is reported (WARN), not fatal. A bad message
that stays latched is refused again after a restart, never a crash.

Parameters
----------
task : str, default "task1"   the scene generator's rule (as the world's ``task``): pool
                              scenes are scenes the world would make; the learner's
                              candidates alone decide which one is proposed
pool : int, default 32        scenes considered per proposal
seed : int, default 2000      seeds the pools
max_instances : int, default 2000  a larger demonstration is left out (as the learner's)
session : str, default ""     the teaching session: a demonstration or model that names
                              another one (another graph in this namespace) is refused,
                              WARN (:mod:`.saved_state`), and never proposed for (a
                              demonstration history of another, never followed); its
                              proposals name it

"""
from __future__ import annotations

import re
import sys

import numpy as np
from rclpy.node import Node
from std_msgs.msg import Header

from pbd_learner.dataset import DatasetError
from pbd_learner.nodes.schema_msgs import read_demonstration, schema_from_msg
from pbd_learner.schema import DemonstrationInput, Intake, MAX_INSTANCES, SchemaError
from pbd_learner.wording import count
from pbd_msgs.msg import (Demonstration, DemonstrationHistory, FeatureSchema as FeatureSchemaMsg,
                          Scene as SceneMsg, TaskModel)
from pbd_tools import graph
from pbd_tools.health import Health, OK, refused_foreign, WARN
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile, subscribe_latched
from pbd_tools.spin import spin_node

from .learned_demonstrations import LearnedDemonstrations
from .saved_state import own_session_param
from .scene_msgs import scene_to_msg
from ..active_teaching import propose_scene
from ..matching_task import sample_scene, TASKS
from ..scene_ids import run_token

PARAMETERS = (
    Param("task", "task1", "rule of the scene generator", read_only=True, choices=tuple(TASKS)),
    Param("pool", 32, "scenes considered per proposal", read_only=True, minimum=1),
    Param("seed", 2000, "seeds the pools of candidate scenes", read_only=True, minimum=0),
    Param("max_instances", MAX_INSTANCES, "a demonstration of more instances is left out",
          read_only=True, minimum=1),
    own_session_param("proposer"),
)


_PROPOSAL = re.compile(r"^proposal-[0-9a-z]{6}-(\d+)$")


def proposal_id(token: str, demonstrations: int) -> str:
    """Return the id of a proposal after the model of ``demonstrations`` demonstrations."""
    return f"proposal-{token}-{demonstrations:03d}"


def proposal_count(scene_id: str) -> int | None:
    """Return the demonstration count a proposal id answers (None: not a proposal's id)."""
    match = _PROPOSAL.match(scene_id)
    return int(match.group(1)) if match else None


class ProposerNode(Node):

    def __init__(self, **kwargs):
        super().__init__("proposer", **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.session = p["session"]
        self.rule = TASKS[p["task"]]
        self.pool = p["pool"]
        self.rng = np.random.default_rng(p["seed"])
        self.token = run_token()
        self.demos = LearnedDemonstrations()
        self.seen: set[str] = set()
        self.proposed_for: set[str] = set()
        self.waiting_model: TaskModel | None = None
        self.intake = Intake(max_instances=p["max_instances"],
                             hold_limit=graph.DEMONSTRATION_HISTORY)
        self.proposal_pub = self.create_publisher(SceneMsg, graph.PROPOSAL.name,
                                                  profile(graph.PROPOSAL))
        self.health = Health(self)
        subscribe_latched(self, FeatureSchemaMsg, graph.SCHEMA, self._on_schema)
        # Raw, as the learner's: a huge demonstration is refused before it is built.
        subscribe_latched(self, Demonstration, graph.DEMONSTRATIONS, self._on_demonstration,
                          raw=True)
        self.create_subscription(TaskModel, graph.MODEL.name, self._on_model, profile(graph.MODEL))
        subscribe_latched(self, DemonstrationHistory, graph.HISTORY, self._on_history)

    def _on_schema(self, msg: FeatureSchemaMsg) -> None:
        try:
            schema = schema_from_msg(msg)
            if schema == self.intake.schema:
                return
            due = self.intake.set_schema(
                schema, None if self.demos.data is None else self.demos.data.feature_names)
        except SchemaError as err:
            self.health.report(WARN, msg.schema_id, f"schema refused: {err}")
            return
        for demo, refusal in due:
            self._take(demo, refusal)

    def _on_demonstration(self, raw: bytes) -> None:
        # The same demonstrations the learner learns from, to score candidates on.
        try:
            read = read_demonstration(raw, self.intake.max_instances, known=self.seen)
        except ValueError as err:    # not from a Demonstration publisher: DDS checks types
            self.health.report(WARN, "", f"unreadable demonstration: {err}")
            return
        if read is None:
            return
        demo, refusal = read
        for demo, refusal in [read] if refusal else self.intake.offer(demo):
            self._take(demo, refusal)

    def _take(self, demo: DemonstrationInput, refusal: str) -> None:
        """Add ``demo`` to the data candidates are scored on, or report why not."""
        if not refusal and demo.demonstration_id in self.seen:
            return
        if refused_foreign(self.health, self.session, demo.session_id, demo.name):
            return      # another graph's, in this namespace: not scored on
        if not refusal:
            try:
                self.demos.add(demo)
            except DatasetError as err:
                refusal = str(err)
        if refusal:
            # The learner refuses it too (and reports it): not a proposer failure.
            self.health.report(WARN, demo.demonstration_id, f"{demo.name} left out: {refusal}")
            return
        self.seen.add(demo.demonstration_id)
        # The model for this demonstration may have come first (the two topics are not
        # ordered): it waited for its demonstration, which is here now.
        waiting, self.waiting_model = self.waiting_model, None
        if waiting is not None and waiting.last_demonstration_id == demo.demonstration_id:
            self._on_model(waiting)
        elif waiting is not None:
            self.waiting_model = waiting

    def _on_history(self, msg: DemonstrationHistory) -> None:
        """Leave out of the data what the learner leaves out now (see the module)."""
        if refused_foreign(self.health, self.session, msg.session_id,
                           "demonstration history"):
            return      # another graph's learner's: never followed
        lost = self.demos.follow([d.demonstration_id for d in msg.demonstrations],
                                 left_out_of(msg))
        for demo_id in lost:
            self.health.report(WARN, demo_id,
                               f"demonstration {demo_id} was restored, but the proposer "
                               f"forgot it (it keeps the {self.demos.retracted_kept} newest "
                               f"retracted): its proposals go on without it")

    def _on_model(self, model: TaskModel) -> None:
        if refused_foreign(self.health, self.session, model.session_id,
                           f"model {model.revision}"):
            return      # another graph's learner, in this namespace: never proposed for
        try:
            self._propose(model)
        except (DatasetError, ValueError, KeyError, IndexError) as err:
            # A model that does not fit the demonstrations here (a stray one on ``model``).
            self.health.report(WARN, model.last_demonstration_id,
                               f"no proposal for model revision {model.revision}: {err}")

    def _propose(self, model: TaskModel) -> None:
        demo_id = model.last_demonstration_id
        if not model.tree or model.open_question_id or demo_id in self.proposed_for:
            return
        if demo_id not in self.seen:
            self.waiting_model = model      # proposed for once its demonstration arrives
            return
        if self.demos.data is None:         # all it learns from is retracted: no tree to
            return                          # tell candidates apart (the learner has none)
        self.proposed_for.add(demo_id)
        candidates = [tuple(model.subset)] + [tuple(a.features) for a in model.alternatives]
        scene_id = proposal_id(self.token, model.demonstrations)
        pool = [sample_scene(self.rule, self.rng, scene_id=scene_id) for _ in range(self.pool)]
        index, survivors = propose_scene(self.demos.data, candidates, pool)
        msg = scene_to_msg(pool[index])
        msg.header = Header(stamp=self.get_clock().now().to_msg())
        msg.session_id = self.session     # another graph's instructor never shows it
        self.proposal_pub.publish(msg)
        on = count(self.demos.data.n_demonstrations, "demonstration")
        text = (f"proposal after {demo_id} (scored on {on}): scene {index} of {len(pool)}, "
                f"expected {survivors:.2f} of {len(candidates)} candidate subsets left"
                if len(candidates) > 1 else
                f"proposal after {demo_id} (scored on {on}): any scene (one candidate "
                f"subset)")
        self.health.report(OK, demo_id, text)


def left_out_of(history: DemonstrationHistory) -> set[tuple[str, str]]:
    """
    Return what the learner leaves out of its data now: (demonstration id, block id).

    Block id "" stands for a whole demonstration retracted; a placement is left out when
    it is retracted or its instructor answered that it was a mistake (as the learner's
    replay does, :mod:`pbd_learner.learning_session`).
    """
    left_out = set()
    for d in history.demonstrations:
        if d.retracted:
            left_out.add((d.demonstration_id, ""))
        left_out.update((d.demonstration_id, p.block_id) for p in d.placements
                        if p.retracted or p.answer == "mistake")
    return left_out


def main(args=None) -> int:
    return spin_node(ProposerNode, args)


if __name__ == "__main__":
    sys.exit(main())
