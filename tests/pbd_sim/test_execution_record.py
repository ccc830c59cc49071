"""
The executor's saved state (pbd_sim.execution_record), without ROS: restarts, bounds, format.

``data/executor-before-split.json`` is an ``executor.json`` written by the executor node
before its state moved into :class:`ExecutionRecord` (commit c4aa241): two executions of
models 1 and 2, the first judged wrong with a correction of b0 to p0, then killed while it
ran a third (model 3).
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from pbd_sim.execution_record import (Execution, ExecutionRecord, model_key, ReceivedModels,
                                      Verdict)
from pbd_sim.judging import judge
from pbd_sim.matching_task import scene_from_seed, TASKS

BEFORE_SPLIT = Path(__file__).parent / "data" / "executor-before-split.json"


class Saved:
    """The ``save`` callable of a record: every document it was handed, as JSON text."""

    def __init__(self):
        self.documents: list[str] = []

    def __call__(self, document: dict) -> None:
        self.documents.append(json.dumps(document))

    @property
    def last(self) -> dict:
        return json.loads(self.documents[-1])


def finish(record: ExecutionRecord, revision: int, key: str, seed: int = 3) -> str:
    """Run one execution of model ``revision`` to its report in ``record``: its id."""
    execution_id, _ = record.begin(revision)
    scene = scene_from_seed(TASKS["task1"], seed)
    robot = {b.id: scene.places[0].id for b in scene.blocks}
    record.finish(execution_id, revision, key, scene, robot,
                  {"execution_id": execution_id, "message": "5/5 blocks placed"})
    return execution_id


def test_a_restart_after_a_crash_mid_execution_interrupts_it_and_numbers_on():
    before = Saved()
    first = ExecutionRecord("aaaaaa", save=before)
    done = finish(first, 1, "key-1")
    assert first.begin(2) == ("exec-aaaaaa-2", 2)    # killed here: saved as running
    assert before.last["running"] == {"execution_id": "exec-aaaaaa-2", "revision": 2}

    after = Saved()
    second = ExecutionRecord("bbbbbb", save=after)
    assert second.restore(before.last) == ("exec-aaaaaa-2", 2)
    assert list(second.executions) == [done, "exec-aaaaaa-2"]
    assert second.executions["exec-aaaaaa-2"].interrupted
    assert after.last["running"] is None     # saved again at once: interrupted, not running
    assert after.last["executions"]["exec-aaaaaa-2"] == {"revision": 2, "interrupted": True}
    # the model it finished is not executed again; the interrupted one's model is
    assert not second.take_model("key-1") and second.take_model("key-2")
    assert not second.take_model("key-2")    # queued now: not twice
    assert second.begin(2) == ("exec-bbbbbb-3", 3)   # the new token, the count goes on
    assert second.last_report == {"execution_id": done, "message": "5/5 blocks placed"}


def test_a_failed_execution_is_no_interruption():
    saved = Saved()
    record = ExecutionRecord("aaaaaa", save=saved)
    record.begin(4)
    record.abandon()
    assert ExecutionRecord("bbbbbb").restore(saved.last) is None
    assert saved.last["count"] == 1 and saved.last["executions"] == {}


def test_a_finished_execution_is_saved_then_forgotten_after_the_keep_limit():
    saved = Saved()
    record = ExecutionRecord("aaaaaa", executions_kept=2, models_kept=2, save=saved)
    first = finish(record, 11, "key-11")
    entry = saved.last["executions"][first]
    assert entry["revision"] == 11 and entry["verdict"] is None
    assert saved.last["running"] is None   # a restart now interrupts nothing
    assert ExecutionRecord("bbbbbb").restore(saved.last) is None
    assert entry["scene"]["scene_id"] == scene_from_seed(TASKS["task1"], 3).scene_id
    assert set(entry["robot"]) == {"b0", "b1", "b2", "b3", "b4"}
    second, third = finish(record, 12, "key-12"), finish(record, 13, "key-13")
    assert list(record.executions) == [second, third]
    assert list(saved.last["executions"]) == [second, third]
    assert saved.last["finished"] == ["key-12", "key-13"]
    refused = judge(record, Verdict(first, True))
    assert not refused.accepted
    assert refused.message.startswith(f"unknown execution id {first!r} (known: {second}, "
                                      f"{third}; the executor takes verdicts for its 2 newest")
    assert judge(record, Verdict(second, True)).accepted
    again = ExecutionRecord("bbbbbb", executions_kept=2, models_kept=2)
    again.restore(saved.last)
    assert again.executions[second].verdict.correct is True


def test_a_document_of_a_larger_bound_is_cut_on_restore():
    saved = Saved()
    big = ExecutionRecord("aaaaaa", executions_kept=5, models_kept=5, save=saved)
    ids = [finish(big, r, f"key-{r}") for r in range(1, 6)]
    small = Saved()
    record = ExecutionRecord("bbbbbb", executions_kept=2, models_kept=3, save=small)
    record.restore(saved.last)
    assert list(record.executions) == ids[-2:]
    assert small.last["finished"] == ["key-3", "key-4", "key-5"]
    assert not record.take_model("key-3") and record.take_model("key-2")


def test_memory_and_the_document_stay_bounded_over_hundreds_of_executions():
    """300 judged executions of 300 models: what is kept stops growing at the bounds."""
    saved = Saved()
    record = ExecutionRecord("aaaaaa", save=saved)   # 64 executions, 32 models
    sizes = {}
    for n in range(1, 301):
        key = model_key("paper", f"demo-{n}", ["f1"], [])
        assert record.take_model(key)
        execution_id = finish(record, n, key, seed=n)
        assert judge(record, Verdict(execution_id, n % 2 == 0)).accepted
        sizes[n] = len(saved.documents[-1])
    assert len(record.executions) == 64
    assert len(record.finished) == 32 and len(record.taken) == 32
    # the same number of entries, with ids one digit longer at most: within a few percent
    assert sizes[300] < 1.05 * sizes[100]
    assert sizes[100] > 30 * sizes[1]


def test_a_session_saved_before_the_split_resumes():
    document = json.loads(BEFORE_SPLIT.read_text())
    saved = Saved()
    record = ExecutionRecord("newtok", save=saved)
    assert record.restore(document) == ("exec-crx280-3", 3)
    judged, open_ = "exec-crx280-1", "exec-crx280-2"
    assert record.executions[judged].verdict == Verdict(
        judged, False, "old", (("b0", "p0"),), (1798113992, 291464528))
    assert record.executions[open_].robot == {"b0": "p0", "b1": None, "b2": "p1", "b3": None,
                                              "b4": None}
    # what it had is saved as it was (only the running one became interrupted)
    for execution_id in (judged, open_):
        assert saved.last["executions"][execution_id] == document["executions"][execution_id]
    assert saved.last["finished"] == document["finished"]
    assert saved.last["last_report"] == document["last_report"]
    assert not record.take_model(document["finished"][0])
    # verdicts as before: the judged one again is the same, the other takes one
    assert "same verdict" in judge(record, Verdict(judged, False, "", (("b0", "p0"),))).message
    assert not judge(record, Verdict(judged, True)).accepted
    taken = judge(record, Verdict(open_, False, "", (("b1", "p2"),)))
    assert taken.accepted and taken.correction["demonstration_id"] == f"correction-{open_}"
    assert "interrupted" in judge(record, Verdict("exec-crx280-3", True)).message
    assert record.begin(3) == ("exec-newtok-4", 4)


@pytest.mark.parametrize("document", [{"executions": {"e": {"scene": {}}}},
                                      {"executions": []}, {"running": {"revision": 1}},
                                      {"count": "many"}])
def test_a_document_that_is_no_executor_state_is_refused_and_changes_nothing(document):
    saved = Saved()
    record = ExecutionRecord("aaaaaa", save=saved)
    finish(record, 1, "key-1")
    before = saved.documents[-1]
    with pytest.raises(ValueError, match="executor.json is not an executor state"):
        record.restore(document, source="executor.json")
    assert json.dumps(record.document()) == before and len(saved.documents) == 2


def test_verdicts_are_kept_as_the_judgment_message_fields():
    verdict = Verdict("exec-a-1", False, "b0 belongs on p0", (("b0", "p0"),), (17, 5))
    data = verdict.to_data()
    assert data == {"header": {"stamp": {"sec": 17, "nanosec": 5}, "frame_id": ""},
                    "execution_id": "exec-a-1", "correct": False, "comment": "b0 belongs on p0",
                    "corrections": [{"block_id": "b0", "place_id": "p0"}]}
    assert Verdict.from_data(json.loads(json.dumps(data))) == verdict
    assert Execution.from_data({"revision": 2, "interrupted": True}).interrupted


def test_the_model_key_is_the_digest_executor_json_files_hold():
    # Made by the node before the split for a TaskModel with these fields: a session saved
    # then does not execute its models again.
    assert model_key("exact", "demo-scene-seed5-k3x9f2-1", ["f1", "outside_shape"],
                     [["f2", "size"], ["f3", "f9"]]) \
        == "50e3d8afbe3228ca9b49b6358f6ba54985d8b768b0992687f79b818d8dd347dd"
    assert model_key("exact", "demo-scene-seed5-k3x9f2-1", ["f1", "outside_shape"],
                     [["f2", "size"]]) != model_key("exact", "demo-scene-seed5-k3x9f2-1",
                                                    ["f1", "outside_shape"], [["f3", "f9"]])


class Model:
    def __init__(self, revision, tree=("node",), open_question_id=""):
        self.revision, self.tree, self.open_question_id = revision, list(tree), open_question_id


def test_goals_name_the_newest_kept_revisions():
    models = ReceivedModels(kept=2)
    assert models.to_execute(0) == (None, "no model yet: demonstrate the task first")
    for revision in (1, 2, 3):
        models.add(Model(revision))
    assert models.to_execute(0)[0].revision == 3 and models.to_execute(2)[0].revision == 2
    assert models.to_execute(1) == (None, "no model with revision 1 (known: 2, 3; the executor "
                                          "keeps the 2 newest)")
    models.add(Model(4, tree=()))
    models.add(Model(5, open_question_id="question-001"))
    assert models.to_execute(4) == (None, "model 4 has no decision tree yet")
    assert models.to_execute(0) == (None, "model 5 waits for the answer to question-001")
    models.add(Model(4))            # received again: the newest, and kept
    assert sorted(models.models) == [4, 5] and models.to_execute(4)[0].tree == ["node"]


@pytest.mark.parametrize("value, refused", [("", False), ("teach-1", False),
                                            ("../etc", True), (".hidden", True)])
def test_the_executor_session_parameter_refuses_what_is_no_folder_name(value, refused):
    from pbd_sim.nodes.executor_node import PARAMETERS
    from pbd_tools.session_folders import session_id_refusal

    session = next(p for p in PARAMETERS if p.name == "session")
    assert (session.refusal(value) is not None) == refused
    assert session.refusal(value) == session_id_refusal(value)
