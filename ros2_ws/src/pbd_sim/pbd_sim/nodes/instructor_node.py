"""
The scripted instructor: teaches a matching task until the robot gets it right.

One round of the paper's loop (Section II.C): load a scene, put every block on its
matching place under the hidden rule, press finish, wait for the learner's model and the
robot's execution of it, judge the execution block by block and give the verdict through
the judgment service. After a wrong execution it demonstrates again, until a correct one
or ``max_demonstrations``. It prints one line per demonstration and a summary, and exits
0 when the robot learned the task (so ``on_exit: shutdown`` ends the launch with it).
A person can take its place with ``pbd judge`` and the teaching console.

Mistakes: with ``mistakes`` (or ``mistake_rate``) it puts some blocks on a wrong place
(:class:`pbd_sim.errors.PlacementErrors`, seeded), as a person sometimes does, and
remembers which.

Questions: the model for a demonstration may carry an open question
(``TaskModel.open_question_id``), and the executor acts only on a model with none. With
``answer_questions`` the instructor then reads the question with that id on
``question``, answers it truthfully (a placement: was it one of its mistakes? a feature:
is it one of the rule's?) through ``answer_question``, prints the exchange
(``question-001: In demonstration ... Was that a mistake? mistake``) and waits for the
next model revision for the same demonstration, until one has no open question; that
model's execution is the one it judges. Without it, the instructor waits (up to
``step_timeout`` per question) for someone else to answer (``pbd answer``).

Corrections: with ``corrections``, a wrong verdict says where each misplaced block
belongs (``Judge.corrections``); the executor sends that to the learner as a partial
demonstration, and the instructor judges the robot's next execution, instead of
demonstrating a whole new scene, until the robot is right, or ``max_corrections`` times;
then it judges without corrections and demonstrates a new scene.

Resuming: every call to another node is retried with backoff while it restarts
(:mod:`pbd_tools.protocol`), as ``requester="instructor"`` and with a request id that
names the step (``instructor-<token>-<n>-place-b2``), so a repeated step is carried out
once. With ``session`` set the instructor keeps its progress in ``instructor.json`` of
the session's folder (:mod:`pbd_tools.session_folders`), saved after every step: the
demonstrations given, the position in its scene sequence, its mistakes (and their
generator), the demonstration in progress (scene, placements done), what it waits for
(the execution after a demonstration or a correction, and the verdict it decided on) and
the executions it judged. A restarted instructor with the same session continues where it
stopped: it finishes the demonstration in progress (the world kept the scene and its
placements), never gives a finished one again, gives a decided verdict again (the
executor accepts the same verdict twice without change) and never judges another
execution of the same model: it matches executions by model revision (unique) and
execution id. A session whose teaching ended ends again at once with the same exit code.
Scene ids carry a token of the teaching (six random characters, kept in the session):
``task1-random-s1-k3x9f2-001``.

Parameters
----------
task : str, default "task1"          the hidden rule (see pbd_sim.matching_task.TASKS)
instructor : str, default "random"   "random" or "deliberate" scenes (Section III)
seed : int, default 1                seeds the instructor's scenes
max_demonstrations : int, default 24
use_arm : bool, default False        demonstrate with the arm instead of by hand
follow_proposals : bool, default False  after the first, demonstrate the scenes the robot
                                     proposes (needs the proposer node)
answer_questions : bool, default False  answer the robot's questions truthfully
mistakes : int, default 0            wrong placements at random among the first
                                     ``mistakes_within`` demonstrations
mistakes_within : int, default 2     early, so the mistake is made while the robot still learns
                                     (12 reproduces ``pbd compare --mistakes``)
mistake_rate : float, default 0.0    each placement wrong with this probability
corrections : bool, default False    correct wrong executions instead of re-demonstrating
max_corrections : int, default 3     corrections of one demonstration's executions, at most
stop_when : str, default "converged" "correct": stop at the first correct execution (Section
                                     II.C); "converged": also wait for training and testing
                                     accuracy both at 100% (Fig. 2)
step_timeout : float, default 120.0  bound (s) on each wait for another node
session : str, default ""            keep instructor.json in this session's folder ("": memory
                                     only); an id that is no folder name is refused at start.
                                     A model, execution report, scene, proposal or question
                                     that names another session is refused, WARN, and never
                                     waited on or answered

"""
from __future__ import annotations

import dataclasses
import sys
import threading

import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node

from pbd_learner.wording import count
from pbd_msgs.msg import (Correction, ExecutionReport, Placement, Question as QuestionMsg,
                          Scene as SceneMsg, TaskModel)
from pbd_msgs.srv import AnswerQuestion, FinishDemonstration, Judge, PlaceBlock, ResetScene
from pbd_tools import graph
from pbd_tools.health import ERROR, Health, refused_foreign, WARN
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.protocol import call, Latest, ProtocolError, teaching_clients
from pbd_tools.qos import profile
from pbd_tools.session_folders import state_file, StateFile
from pbd_tools.spin import spin_node

from .proposer_node import proposal_count
from .saved_state import session_param
from .scene_msgs import scene_from_msg, scene_to_msg
from ..errors import PlacementErrors
from ..instructors import DeliberateInstructor, RandomInstructor
from ..matching_task import correction_id, demonstrate, judge, Scene, TASKS
from ..scene_ids import run_token

INSTRUCTORS = {"random": RandomInstructor, "deliberate": DeliberateInstructor}

PARAMETERS = (
    Param("task", "task1", "the hidden rule", read_only=True, choices=tuple(TASKS)),
    Param("instructor", "random", "random or deliberate scenes", read_only=True,
          choices=tuple(INSTRUCTORS)),
    Param("seed", 1, "seed of the scenes", read_only=True, minimum=0),
    Param("max_demonstrations", 24, "give up after this many demonstrations", read_only=True,
          minimum=1),
    Param("use_arm", False, "demonstrate with the arm", read_only=True),
    Param("follow_proposals", False, "demonstrate the scene the robot proposes", read_only=True),
    Param("answer_questions", False, "answer the robot's questions truthfully", read_only=True),
    Param("mistakes", 0, "put this many blocks on a wrong place, at random among the first "
          "mistakes_within demonstrations", read_only=True, minimum=0, maximum=60),
    Param("mistakes_within", 2, "the demonstrations the mistakes fall in (12: as pbd compare "
          "--mistakes)", read_only=True, minimum=1, maximum=24),
    Param("mistake_rate", 0.0, "put each block on a wrong place with this probability",
          read_only=True, minimum=0.0, maximum=1.0),
    Param("corrections", False, "after a wrong execution, say where the misplaced blocks "
          "belong instead of only judging", read_only=True),
    Param("max_corrections", 3, "with corrections: correct one demonstration's executions at "
          "most this many times, then demonstrate again", read_only=True, minimum=1,
          maximum=24),
    Param("step_timeout", 120.0, "bound in seconds on each wait for another node",
          read_only=True, check=lambda t: None if t > 0 else "step_timeout must be positive"),
    Param("stop_when", "converged", "'correct' (first correct execution) or 'converged' (and "
          "both accuracies at 100%)", read_only=True, choices=("correct", "converged")),
    session_param("instructor"),
)


class InstructorNode(Node):

    def __init__(self, **kwargs):
        super().__init__("instructor", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        p = self.p
        self.rule = TASKS[p["task"]]
        self.scenes = INSTRUCTORS[p["instructor"]](self.rule, np.random.default_rng(p["seed"]))
        if p["mistakes"] > 5 * p["mistakes_within"]:
            raise InvalidParameterValueException(
                "mistakes", p["mistakes"], f"{p['mistakes']} mistakes do not fit in "
                f"{p['mistakes_within']} demonstrations of 5 blocks (raise mistakes_within)")
        self.errors = PlacementErrors(np.random.default_rng([p["seed"], 1]),
                                      mistakes=p["mistakes"], rate=p["mistake_rate"],
                                      within=p["mistakes_within"])

        group = ReentrantCallbackGroup()
        (self.reset, self.place, self.finish, self.judge,
         self.answer) = teaching_clients(self, group)
        self.model, self.execution, self.proposal = Latest(), Latest(), Latest()
        self.question = Latest()
        self.answered = 0
        self.known_scenes: dict[str, object] = {}
        self._scene_cond = threading.Condition()
        for msg_type, topic, callback in (
                (TaskModel, graph.MODEL, self._own(self.model, "model")),
                (ExecutionReport, graph.EXECUTIONS, self._own(self.execution, "execution")),
                (SceneMsg, graph.PROPOSAL, self._own(self.proposal, "proposal")),
                (QuestionMsg, graph.QUESTION, self._own(self.question, "question")),
                (SceneMsg, graph.SCENE, self._own(None, "scene", self._on_scene))):
            self.create_subscription(msg_type, topic.name, callback, profile(topic),
                                     callback_group=group)
        self.exit_code: int | None = None
        self.health = Health(self)
        self.state = StateFile(state_file(p["session"], "instructor.json"))
        self._restore()

    def _own(self, latest: Latest | None, what: str, then=None):
        """Return a callback that keeps in ``latest`` (or passes to ``then``) this session's."""
        def take(msg) -> None:
            if refused_foreign(self.health, self.p["session"], msg.session_id, what):
                return      # another graph's, in this namespace: never judged or waited on
            (then or latest.set)(msg)
        return take

    def _on_scene(self, msg: SceneMsg) -> None:
        with self._scene_cond:
            self.known_scenes[msg.scene_id] = scene_from_msg(msg)
            self._scene_cond.notify_all()

    def _scene(self, scene_id: str):
        with self._scene_cond:
            if not self._scene_cond.wait_for(lambda: scene_id in self.known_scenes,
                                             self.p["step_timeout"]):
                raise ProtocolError(f"scene {scene_id} was never published")
            return self.known_scenes[scene_id]

    # ---------------------------------------------------------------- progress
    def _restore(self) -> None:
        """
        Take up the progress saved by the process before (``session``), or start afresh.

        The scene generator is brought to the same position by drawing the scenes drawn
        before again; the mistakes' generator and the mistakes made are restored as saved.
        """
        saved = self.state.load()
        self.progress = {"token": run_token(), "own_scenes": 0, "demonstrations": 0,
                         "corrections": 0, "corrections_now": 0, "answered": 0,
                         "current": None, "pending": None, "last_demonstrations": None,
                         "judged": {}, "finished": None, "errors": None}
        if not saved:
            return
        self.progress.update(saved)
        for _ in range(self.progress["own_scenes"]):
            self.scenes.next_scene()
        if self.progress["errors"]:
            self.errors.rng.bit_generator.state = self.progress["errors"]["rng"]
            self.errors.wrong = {tuple(w) for w in self.progress["errors"]["wrong"]}
        self.answered = self.progress["answered"]
        current = self.progress["current"]
        print(f"resuming: {count(self.progress['demonstrations'], 'demonstration')} given, "
              f"{count(len(self.progress['judged']), 'execution')} judged"
              + (f", demonstration {current['n']} in progress" if current else "")
              + (f", waiting for the execution after {self.progress['pending']['label']}"
                 if self.progress["pending"] else ""), flush=True)

    def _save(self) -> None:
        self.progress["errors"] = {"rng": self.errors.rng.bit_generator.state,
                                   "wrong": sorted(self.errors.wrong)}
        self.progress["answered"] = self.answered
        self.state.save(self.progress)

    def _request_id(self, n: int, step: str) -> str:
        """Return the request id of one step of demonstration ``n`` (the same after a restart)."""
        return f"instructor-{self.progress['token']}-{n}-{step}"

    # ---------------------------------------------------------------- teaching
    def next_scene(self, n: int, own: bool = False):
        """
        Return the scene to demonstrate next and who chose it.

        Following proposals, every scene after the first is the one the robot proposed
        after the last model (for its demonstration count, :func:`proposal_count`);
        ``own`` takes the instructor's next scene instead.
        Scene ids name task, source, seed, this teaching's token and the count
        (``task1-random-s1-k3x9f2-001``), so demonstration ids stay unique across teaching
        sessions that share a learner database, and a resumed session goes on counting.
        """
        last = self.progress["last_demonstrations"]
        if self.p["follow_proposals"] and last is not None and not own:
            msg = self.proposal.wait_for(lambda s: proposal_count(s.scene_id) == last,
                                         f"the robot's proposal after {last} demonstrations",
                                         self.p["step_timeout"])
            scene, source = scene_from_msg(msg), "proposed"
        else:
            scene, source = self.scenes.next_scene(), self.p["instructor"]
            self.progress["own_scenes"] += 1
        scene_id = f"{self.rule.name}-{source}-s{self.p['seed']}-{self.progress['token']}-{n:03d}"
        return dataclasses.replace(scene, scene_id=scene_id), source

    def demonstrate(self, n: int) -> str:
        """
        Demonstrate one scene (with this instructor's mistakes, if it makes any).

        Return the demonstration id. Each step is saved as it is done: a restarted
        instructor carries on with the next one (the world keeps the scene and its
        placements), and repeats at most the step it was in, under the same request id.
        """
        timeout = self.p["step_timeout"]
        current = self.progress["current"]
        if current is None or current["n"] != n:
            scene, source = self.next_scene(n)
            try:
                right = demonstrate(scene, self.rule)
            except ValueError as err:   # a proposal made for another rule (another graph's)
                self.health.report(WARN, scene.scene_id, f"cannot demonstrate the proposed "
                                   f"scene under {self.rule.name}: {err}; showing one of its "
                                   f"own scenes instead")
                scene, source = self.next_scene(n, own=True)
                right = demonstrate(scene, self.rule)
            moves = self.errors.apply(scene, right, n - 1)
            current = {"n": n, "scene": scene.to_dict(), "source": source, "moves": moves,
                       "reset": False, "placed": []}
            self.progress["current"] = current
            self._save()
            for block_id in sorted(b for b in moves if moves[b] != right[b]):
                print(f"demonstration {n}: {block_id} put on {moves[block_id]} by mistake (it "
                      f"belongs on {right[block_id]})", flush=True)
        scene, source = Scene.from_dict(current["scene"]), current["source"]
        moves = current["moves"]
        if not current["reset"]:
            answer = call(self.reset, ResetScene.Request(
                use_given_scene=True, scene=scene_to_msg(scene), requester="instructor",
                request_id=self._request_id(n, "reset"), session_id=self.p["session"]),
                "reset the scene", timeout, node=self)
            if not answer.success:
                raise ProtocolError(f"reset refused: {answer.message}")
            current["reset"] = True
            self._save()
        for block_id, place_id in moves.items():
            if block_id in current["placed"]:
                continue
            done = call(self.place, PlaceBlock.Request(
                block_id=block_id, place_id=place_id, placed_by=Placement.PLACED_BY_INSTRUCTOR,
                use_arm=self.p["use_arm"], requester="instructor", scene_id=scene.scene_id,
                request_id=self._request_id(n, f"place-{block_id}"),
                session_id=self.p["session"]), f"place {block_id}", timeout, node=self)
            if not done.success:
                raise ProtocolError(f"placing {block_id} on {place_id} failed: {done.message}")
            current["placed"].append(block_id)
            self._save()
        # Named scene and counted placements: an observer that has not heard of them all
        # yet (still reading the world's events, or restarted) answers busy, and the call
        # tries again with backoff.
        finished = call(self.finish, FinishDemonstration.Request(
            instructor=source, request_id=self._request_id(n, "finish"),
            scene_id=scene.scene_id, placements=len(moves), session_id=self.p["session"]),
            "finish the demonstration", timeout, node=self)
        if not finished.success:
            raise ProtocolError(f"finish refused: {finished.message}")
        self.progress.update(demonstrations=n, current=None, pending={
            "demonstration_id": finished.demonstration_id, "label": f"demonstration {n}",
            "source": source, "verdict": None})
        self._save()
        return finished.demonstration_id

    def final_model(self, demo_id: str):
        """
        Return the model for ``demo_id`` with no open question: the one the robot executes.

        While the newest model for the demonstration carries an open question, answer it
        (``answer_questions``) or leave it to someone else, and wait for the next
        revision for the same demonstration (one without that question id).
        """
        timeout = self.p["step_timeout"]
        model = self.model.wait_for(lambda m: m.last_demonstration_id == demo_id,
                                    f"model after {demo_id}", timeout)
        while model.open_question_id:
            asked = model.open_question_id
            if self.p["answer_questions"]:
                self.answer_question(asked)
            else:
                self.get_logger().info(f"model {model.revision} waits for the answer to {asked} "
                                       f"(pbd answer {asked} ...)")
            model = self.model.wait_for(
                lambda m: m.last_demonstration_id == demo_id and m.open_question_id != asked,
                f"model after the answer to {asked}", timeout)
        return model

    def truthful_answer(self, question) -> str:
        """
        Return what this instructor knows.

        Whether a feature is one of the rule's, whether a placement was one of its mistakes (a
        correction never is).
        """
        if question.kind == QuestionMsg.KIND_FEATURE:
            return "yes" if question.feature in self.rule.relevant_features else "no"
        scene_id = question.demonstration_id.removeprefix("demo-")
        return "mistake" if self.errors.was_mistake(scene_id, question.block_id) else "intended"

    def answer_question(self, question_id: str) -> None:
        """Answer the open question ``question_id`` truthfully and print the exchange."""
        timeout = self.p["step_timeout"]
        question = self.question.wait_for(lambda q: q.question_id == question_id,
                                          f"question {question_id}", timeout)
        answer = self.truthful_answer(question)
        reply = call(self.answer, AnswerQuestion.Request(
            question_id=question_id, answer=answer, session_id=self.p["session"]),
            f"answer {question_id}", timeout, node=self)
        self.answered += reply.accepted
        self._save()
        print(f"{question_id}: {question.text} {answer}"
              + ("" if reply.accepted else f" [answer refused: {reply.message}]"), flush=True)

    def verdict(self, model) -> dict:
        """
        Judge the robot's execution of ``model`` block by block; return the verdict to give.

        The execution is the newest report for the model's revision not judged yet (model
        revisions are unique, execution ids too). With ``corrections``, the verdict says
        where the wrongly placed blocks belong. The verdict is saved before it is given.
        """
        judged = self.progress["judged"]
        report = self.execution.wait_for(
            lambda r: r.model_revision == model.revision and r.execution_id not in judged,
            f"execution of model {model.revision}", self.p["step_timeout"])
        scene = self._scene(report.scene_id)
        final = {pl.block_id: (pl.place_id if pl.moved else None) for pl in report.placements}
        try:
            verdicts = judge(scene, self.rule, final)
            right = demonstrate(scene, self.rule)
        except ValueError as err:
            # A scene this instructor's rule does not fit: not one it loaded (the world
            # samples for another task, or another graph's execution reached it). Say so,
            # judge nothing, and teach on.
            self.health.report(WARN, report.execution_id,
                               f"cannot judge execution {report.execution_id} of scene "
                               f"{report.scene_id} under {self.rule.name}: {err}; not "
                               f"judged, teaching on")
            judged[report.execution_id] = {"revision": model.revision, "correct": False,
                                           "accepted": False, "label": "not judged"}
            self._save()
            return None
        wrong = [reason for _, ok, reason in verdicts if not ok]
        # a correction is learnt from and executed again: only while this demonstration's
        # corrections last, or the executor would run the correction's model while the
        # instructor already resets the world for its next demonstration
        correcting = (self.p["corrections"] and wrong and self.progress.get("corrections_now", 0)
                      < self.p["max_corrections"])
        fixes = [[b, right[b]] for b, ok, _ in verdicts if not ok] if correcting else []
        test = f"{model.test_accuracy:.2f}" if model.has_test_accuracy else "-"
        verdict = {
            "execution_id": report.execution_id, "revision": model.revision,
            "correct": not wrong, "comment": "; ".join(wrong) or "all blocks on matching places",
            "corrections": fixes, "blocks": len(verdicts), "right": len(verdicts) - len(wrong),
            "model": {"subset": list(model.subset), "train": f"{model.train_accuracy:.2f}",
                      "test": test, "converged": bool(model.converged),
                      "strategy": model.strategy, "demonstrations": model.demonstrations}}
        self.progress["pending"]["verdict"] = verdict
        self._save()
        return verdict

    def give_verdict(self, verdict: dict, label: str):
        """
        Give ``verdict`` through the judgment service and print it; return (correct, correction).

        The correction is the correction's demonstration id, or None. Given again after a
        restart, the executor accepts the same verdict once more without change.
        """
        fixes = [Correction(block_id=b, place_id=q) for b, q in verdict["corrections"]]
        answer = call(self.judge, Judge.Request(
            execution_id=verdict["execution_id"], correct=verdict["correct"],
            comment=verdict["comment"], corrections=fixes, session_id=self.p["session"]),
            "judge the execution",
            self.p["step_timeout"], node=self)
        model = verdict["model"]
        shown = " (proposed scene)" if self.progress["pending"]["source"] == "proposed" else ""
        print(f"{label}{shown}: subset [{', '.join(model['subset'])}] "
              f"train {model['train']} test {model['test']} "
              f"verdict {'correct' if verdict['correct'] else 'wrong'} "
              f"({verdict['right']}/{verdict['blocks']} blocks right)"
              + (f", {len(fixes)} corrected" if fixes and answer.accepted else "")
              + ("" if answer.accepted else f" [judgment refused: {answer.message}]"),
              flush=True)
        correction = (correction_id(verdict["execution_id"]) if fixes and answer.accepted
                      else None)
        self.progress["judged"][verdict["execution_id"]] = {
            "revision": verdict["revision"], "correct": verdict["correct"],
            "accepted": answer.accepted, "label": label}
        return verdict["correct"], correction

    def teach(self) -> int:
        """
        Teach until the robot learned the task (0) or ``max_demonstrations`` (1).

        A resumed session goes on from its saved progress; one that ended ends again at once.
        """
        log = self.get_logger()
        log.info(f"teaching {self.rule.name} ({self.p['instructor']} instructor, seed "
                 f"{self.p['seed']}); true features: {', '.join(self.rule.relevant_features)}")
        progress, limit = self.progress, self.p["max_demonstrations"]
        if progress["finished"] is not None:
            print(f"summary: this session's teaching ended already (exit "
                  f"{progress['finished']})", flush=True)
            return progress["finished"]
        true_set = ", ".join(self.rule.relevant_features)
        while progress["pending"] is not None or progress["demonstrations"] < limit:
            if progress["pending"] is None:
                progress["corrections_now"] = 0
                self.demonstrate(progress["demonstrations"] + 1)
            pending = progress["pending"]
            verdict = pending["verdict"] or self.verdict(
                self.final_model(pending["demonstration_id"]))
            if verdict is None:         # an execution it could not judge (said why)
                progress["pending"] = None
                self._save()
                continue
            correct, correction = self.give_verdict(verdict, pending["label"])
            model = verdict["model"]
            progress["last_demonstrations"] = model["demonstrations"]
            progress["last_subset"] = model["subset"]
            # a corrected execution is learnt from, and the robot tries again
            if correction is not None:
                progress["corrections"] += 1
                progress["corrections_now"] = progress.get("corrections_now", 0) + 1
                progress["pending"] = {"demonstration_id": correction, "verdict": None,
                                       "label": f"correction {progress['corrections']}",
                                       "source": pending["source"]}
                self._save()
                continue
            progress["pending"] = None
            if correct and (model["converged"] or self.p["stop_when"] == "correct"):
                if not learned(model["subset"], self.rule):
                    # Right on this scene, but with other features than the rule's: it
                    # has not learned the task, and may be wrong on the next scene.
                    print(f"teaching on: the execution after {pending['label']} was right, "
                          f"but subset [{', '.join(model['subset'])}] is not the true "
                          f"feature set [{true_set}]", flush=True)
                    self._save()
                    continue
                extra = "".join(f" and {count(k, what)}" for k, what in
                                ((progress["corrections"], "correction"),
                                 (self.answered, "answer")) if k)
                print(f"summary: learned {self.rule.name} after "
                      f"{progress['demonstrations']} demonstrations{extra} with "
                      f"strategy {model['strategy']}; subset [{', '.join(model['subset'])}] "
                      f"is the true feature set [{true_set}]"
                      + (f"; {count(len(self.errors.wrong), 'placement')} demonstrated "
                         f"wrong on purpose" if self.errors.wrong else ""), flush=True)
                progress["finished"] = 0
                self._save()
                return 0
            self._save()
        last = progress.get("last_subset") or []
        print(f"summary: {self.rule.name} not learned within {limit} demonstrations; last "
              f"subset [{', '.join(last)}]"
              + ("" if learned(last, self.rule) else f", not the true feature set [{true_set}]"),
              flush=True)
        progress["finished"] = 1
        self._save()
        return 1


def learned(subset, rule) -> bool:
    """
    Return whether a robot whose execution was right has learned ``rule``: what exit 0 means.

    A right execution (and, with ``stop_when`` converged, accuracies at 100%) with its
    subset the rule's true feature set. Right with other features fits the scenes shown
    but not the task (docs/graph.md, "What learned means").
    """
    return set(subset) == set(rule.relevant_features)


def teach(node: InstructorNode) -> int:
    """Run the instructor's whole session; a stuck graph ends it with exit code 3."""
    try:
        return node.teach()
    except ProtocolError as err:
        node.health.report(ERROR, "", str(err))
        return 3


def main(args=None) -> int:
    return spin_node(InstructorNode, args, threads=2, work=teach)


if __name__ == "__main__":
    sys.exit(main())
