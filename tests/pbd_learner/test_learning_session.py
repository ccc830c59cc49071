"""
The learner's session.

Questions about suspects and features, answers, retractions, and a replay from the
store that gives the same model.
"""
import numpy as np
import pytest

from pbd_learner.demonstration_store import DemonstrationStore
from pbd_learner.learning_session import LearningSession, QuestionError, RetractionError
from pbd_learner.questions import QuestionPolicy
from pbd_learner.refinement import IncrementalLearner
from pbd_sim import matching_task as mt
from pbd_sim.errors import PlacementErrors
from pbd_sim.instructors import RandomInstructor


def demonstrations(n, seed=3, mistakes=1, within=4, task="task1"):
    rule = mt.TASKS[task]
    instructor = RandomInstructor(rule, np.random.default_rng(seed))
    errors = PlacementErrors(np.random.default_rng(7), mistakes=mistakes, within=within)
    out = []
    for i in range(n):
        scene = instructor.next_scene()
        out.append(mt.demonstration_record(
            scene, rule, errors.apply(scene, mt.demonstrate(scene, rule), i)))
    return out, errors


def feed(session, records):
    for r in records:
        session.add_demonstration(r["demonstration_id"], r["features"], r["instances"],
                                  r["labels"], blocks=r["blocks"], places=r["places"],
                                  instructor="test", scene_id=r["scene_id"])


def snapshot(session):
    u = session.update
    return (u.subset, u.alternatives, [(s.demonstration_id, s.block_id) for s in u.suspects],
            u.demonstration, session.question)


def test_the_robot_asks_about_its_suspect_and_a_mistake_answer_leaves_it_out(tmp_path):
    records, errors = demonstrations(6)
    (scene_id, block), = errors.wrong
    session = LearningSession(DemonstrationStore(tmp_path / "s.sqlite3"), "robust")
    feed(session, records)
    q = session.question
    assert q.kind == "placement"
    assert (q.demonstration_id, q.block_id) == (f"demo-{scene_id}", block)
    assert q.question_id == "question-001"
    assert q.text.startswith(f"In demonstration demo-{scene_id} you put {block} on {q.place_id};")
    assert q.text.endswith(f"everything else says {q.suggested_place_id}. Was that a mistake?")
    with pytest.raises(QuestionError, match="no open question question-009"):
        session.answer("question-009", "mistake")
    with pytest.raises(QuestionError, match="'yes' does not answer question-001"):
        session.answer("question-001", "yes")
    update, message = session.answer("question-001", "mistake")
    assert update.suspects == () and "was a mistake (left out)" in message
    assert session.question is None            # nothing left to ask (features: off)
    with pytest.raises(QuestionError, match="none is open"):
        session.answer("question-001", "mistake")
    # the answer is stored: a new session on the same file asks and knows the same
    again = LearningSession(DemonstrationStore(tmp_path / "s.sqlite3"), "robust")
    assert snapshot(again) == snapshot(session)


def test_intended_keeps_the_placement_and_skip_moves_on(tmp_path):
    records, errors = demonstrations(6)
    session = LearningSession(DemonstrationStore(":memory:"), "robust",
                              QuestionPolicy(ask_features=True))
    feed(session, records)
    first = session.question
    _, message = session.answer(first.question_id, "intended")
    assert "intended (kept)" in message
    assert all((s.demonstration_id, s.block_id) != (first.demonstration_id, first.block_id)
               for s in session.update.suspects)
    q = session.question
    assert q is not None and q.subject != first.subject    # never twice about one thing
    assert int(q.question_id[-3:]) > int(first.question_id[-3:])
    update, message = session.answer(q.question_id, "skip")
    assert update is None and "skipped" in message
    # max_questions (2) answers after the last demonstration: no more questions
    assert session.question is None


def test_a_question_id_names_one_question_for_good(tmp_path):
    """
    An answer cannot reach a question it was not given for.

    Across new demonstrations, answers, retractions and a restart, an id is never
    given to another question.
    """
    records, errors = demonstrations(8, mistakes=2, within=5)
    path = tmp_path / "s.sqlite3"
    session = LearningSession(DemonstrationStore(path), "robust",
                              QuestionPolicy(ask_features=True, max_questions=1))
    seen: dict[str, tuple] = {}

    def note(s):
        if s.question is not None:
            assert seen.setdefault(s.question.question_id, s.question.subject) == \
                s.question.subject, s.question

    for r in records:
        feed(session, [r])
        note(session)
    assert seen, "the mistakes should be asked about"
    open_before = session.question
    restarted = LearningSession(DemonstrationStore(path), "robust",
                                QuestionPolicy(ask_features=True, max_questions=1))
    assert restarted.question == open_before          # same question, same id
    (scene_id, block), *_ = sorted(errors.wrong)
    restarted.retract(f"demo-{scene_id}", block)
    note(restarted)
    restarted.retract(f"demo-{scene_id}", block, restore=True)
    note(restarted)
    # one id per subject asked about and not yet answered: a question that comes back
    # (after the retraction was undone) comes back under its old id
    stored = DemonstrationStore(path).questions()
    assert ([q.question_id for q in stored]
            == [f"question-{k:03d}" for k in range(1, len(stored) + 1)])
    assert len({q.subject for q in stored}) == len(stored)
    assert set(seen) == {q.question_id for q in stored}


def test_feature_questions_use_yes_no_skip(tmp_path):
    records, _ = demonstrations(1, mistakes=0)
    session = LearningSession(DemonstrationStore(":memory:"), "exact",
                              QuestionPolicy(ask_features=True))
    feed(session, records)
    q = session.question
    assert q.kind == "feature" and q.text == f"Does {q.feature} matter?"
    with pytest.raises(QuestionError, match="answer yes, no, skip"):
        session.answer(q.question_id, "mistake")
    update, message = session.answer(q.question_id, "no")
    assert q.feature not in update.subset and "does not matter" in message


def test_retraction_is_a_record_replayed_the_same_way_and_bad_requests_change_nothing(tmp_path):
    records, errors = demonstrations(6)
    path = tmp_path / "s.sqlite3"
    session = LearningSession(DemonstrationStore(path), "robust")
    feed(session, records)
    (scene_id, block), = errors.wrong
    before = snapshot(session)
    # take the mistaken placement back: no suspect left, the demonstration count stays
    assert session.retract(f"demo-{scene_id}", block) == \
        (True, f"{block} of demo-{scene_id} retracted")
    after = snapshot(session)
    assert after[2] == [] and after[3] == before[3] and after[0] == before[0]
    for bad, match in ((("nope",), "unknown demonstration 'nope' \\(6 stored"),
                       ((f"demo-{scene_id}", "b9"), "has no block 'b9'")):
        with pytest.raises(RetractionError, match=match):
            session.retract(*bad)
    with pytest.raises(RetractionError, match="was never retracted: nothing to restore"):
        session.retract(records[0]["demonstration_id"], restore=True)
    # idempotent: the same retraction again changes nothing and says so
    assert session.retract(f"demo-{scene_id}", block) == \
        (False, f"{block} of demo-{scene_id} is retracted already: nothing changed")
    assert len(DemonstrationStore(path).retractions()) == 1
    assert snapshot(session) == after
    assert LearningSession(DemonstrationStore(path), "robust").question == session.question
    assert snapshot(LearningSession(DemonstrationStore(path), "robust")) == after
    # a whole demonstration, then restored: the model of before comes back
    session.retract(records[1]["demonstration_id"])
    assert session.update.demonstration == before[3] - 1
    history = {d.demonstration_id: d for d in session.history()}
    assert history[records[1]["demonstration_id"]].retracted
    assert [p.retracted for p in history[f"demo-{scene_id}"].placements].count(True) == 1
    whole = records[1]["demonstration_id"]
    assert session.retract(whole, "b0") == \
        (False, f"the whole of {whole} is retracted already: nothing changed")
    session.retract(whole, restore=True)
    assert session.retract(whole, restore=True) == \
        (False, f"{whole} is restored already: nothing changed")
    session.retract(f"demo-{scene_id}", block, restore=True)
    assert snapshot(session) == before
    store = DemonstrationStore(path)
    assert [(r.block_id, r.retracted) for r in store.retractions()] == \
        [(block, True), ("", True), ("", False), (block, False)]     # the audit trail


def test_the_history_marks_suspects_and_answers():
    records, errors = demonstrations(6)
    session = LearningSession(DemonstrationStore(":memory:"), "robust")
    feed(session, records)
    (scene_id, block), = errors.wrong
    history = session.history()
    assert [d.demonstration_id for d in history] == [r["demonstration_id"] for r in records]
    marked = [(d.demonstration_id, p.block_id) for d in history for p in d.placements
              if p.suspected]
    assert marked == [(f"demo-{scene_id}", block)]
    session.answer(session.question.question_id, "mistake")
    placement = next(p for d in session.history() for p in d.placements
                     if (d.demonstration_id, p.block_id) == (f"demo-{scene_id}", block))
    assert placement.answer == "mistake" and not placement.suspected
    assert all(len(d.placements) == 5 for d in history)


def learnt(learner, records):
    """Give ``learner`` every record of ``records``; return it."""
    for r in records:
        learner.add_demonstration(r["features"], r["instances"], r["labels"],
                                  demonstration_id=r["demonstration_id"], blocks=r["blocks"],
                                  places=r["places"])
    return learner


def test_a_rebuild_reads_no_demonstration_retracted_whole_but_keeps_the_answers_in_place(
        tmp_path, monkeypatch):
    """
    A demonstration retracted whole is not read, yet counts for the answers after it.

    The store keeps every retracted one; the answers given after it are told where they
    were given.
    """
    records, _ = demonstrations(6, mistakes=0)
    kept = [records[i] for i in (0, 1, 2, 4)]
    # the expected model: demonstrations 4 and 6 left out, each answer told where it came
    expected = learnt(IncrementalLearner("exact"), kept[:3])
    told = [expected.last.subset[0]]
    expected.tell(told[0], False)
    learnt(expected, kept[3:])
    told.append(expected.last.subset[0])
    expected.tell(told[1], False)
    # answers told after other demonstrations would give another model (the test can fail)
    assert learnt(IncrementalLearner("exact"), kept).last.subset != expected.last.subset
    shifted = learnt(IncrementalLearner("exact"), kept)
    assert shifted.tell(told[0], False).subset != expected.last.subset

    path = tmp_path / "s.sqlite3"
    store = DemonstrationStore(path)
    session = LearningSession(store, "exact")
    feed(session, records[:4])
    store.add_answer("question-001", "feature", "no", feature=told[0])     # after 4
    feed(session, records[4:])
    store.add_answer("question-002", "feature", "no", feature=told[1])     # after 6
    session.retract(records[3]["demonstration_id"])
    reads = []
    get = store.get
    monkeypatch.setattr(store, "get", lambda demo_id: reads.append(demo_id) or get(demo_id))
    monkeypatch.setattr(DemonstrationStore, "__iter__", lambda self: pytest.fail("read all"))
    session.retract(records[5]["demonstration_id"])
    assert reads == [records[5]["demonstration_id"]] + [r["demonstration_id"] for r in kept]
    monkeypatch.undo()
    want = expected.last
    assert (session.update.subset, session.update.alternatives, session.update.demonstration) \
        == (want.subset, want.alternatives, want.demonstration)
    assert session.last_demonstration_id == records[4]["demonstration_id"]
    assert snapshot(LearningSession(DemonstrationStore(path), "exact")) == snapshot(session)


def test_a_copy_of_a_stored_demonstration_under_a_new_id_is_refused(tmp_path):
    """One demonstration per scene: the same scene under a new id would count twice."""
    from pbd_learner.dataset import DatasetError

    records, _ = demonstrations(3, mistakes=0)
    path = tmp_path / "s.sqlite3"
    session = LearningSession(DemonstrationStore(path), "robust")
    feed(session, records[:2])
    first = records[0]
    copy = dict(first, demonstration_id="copy-of-" + first["demonstration_id"])
    with pytest.raises(DatasetError, match=f"scene {first['scene_id']} is demonstrated "
                                           f"already, by {first['demonstration_id']}: one "
                                           "demonstration per scene"):
        feed(session, [copy])
    assert len(session.store) == 2 and session.update.demonstration == 2
    feed(session, [first])              # the same id again: a quiet re-delivery
    assert len(session.store) == 2
    # A retracted demonstration keeps its scene: restore it, do not send a copy.
    session.retract(first["demonstration_id"])
    with pytest.raises(DatasetError, match=r"\(retracted; restore it instead\)"):
        feed(session, [copy])
    # And so after a restart (the store keeps the scene ids).
    restarted = LearningSession(DemonstrationStore(path), "robust")
    with pytest.raises(DatasetError, match="is demonstrated already"):
        feed(restarted, [copy])
    feed(restarted, [records[2]])       # a new scene is learnt
    assert len(restarted.store) == 3


def test_a_session_gives_its_deadline_to_a_strategy_that_takes_one():
    records, _ = demonstrations(4)
    session = LearningSession(DemonstrationStore(":memory:"), "robust", deadline=0.5)
    feed(session, records)
    assert session.learner.strategy.deadline == 0.5
    session.set_deadline(None)
    assert session.learner.strategy.deadline is None
    session.rebuild("exact")           # a strategy without a deadline takes none
    assert not session.learner.strategy.takes_deadline
    session.set_deadline(0.1)
    assert session.deadline == 0.1
    session.rebuild("robust")
    assert session.learner.strategy.deadline == 0.1
