"""
End to end: a person who makes a mistake, the robot that asks about it, and the history.

The real graph (``pbd launch pbd_sim console.launch.yaml strategy:=robust seed:=6``:
world, observer, learner, proposer, executor, console) runs as processes; headless
Chromium opens the page. The person teaches task1 (the paper's task) by clicking, with
the right places computed from the rule and the attributes the page shows, but in the
third demonstration puts the first block on a wrong place on purpose.

Why the third, and why seed 6. The robust strategy suspects nothing from a single
demonstration, and a mistake in the second is often explained away or confused with a
right placement (two demonstrations are little evidence). Replaying the run with the
library (:class:`pbd_learner.learning_session.LearningSession` with strategy ``robust``, the
demonstrations from :func:`pbd_sim.matching_task.demonstration_record`, the proposer's
scenes from :func:`pbd_sim.active_teaching.propose_scene` with its seed 2000) gives, for
the console's seed 6: scenes scene-seed6, proposal-<token>-001, proposal-<token>-002;
without a mistake
the robot is right after the third demonstration. With b0 of proposal-002 on the first
other place (p0 instead of p2) the robot asks exactly one question, about that
placement (confidence 1.00), and after "mistake" it executes correctly with the true
subset. Every misplacement of b0, b2, b3 or b4 in that demonstration is asked about
first, with confidence 1.00. The test checks that precondition with the library on the
scenes the page showed, so a change in the scenes fails with that reason rather than
with a question that never comes.

The scenes are deterministic when the console takes each proposal: the test waits until
the page shows the proposal for the newest model before it judges (the verdict loads
the next scene, the proposal if it is there).

The second test retracts a demonstration with its Retract button in the history list
and restores it with Restore; it teaches first if fewer than two demonstrations exist,
so it also runs alone.
"""
from __future__ import annotations

from pathlib import Path
import re
import sys

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from console_browser import (misclick, MISTAKE_AT, MISTAKE_LAUNCH, open_tabs,  # noqa: E402
                             start_graph)

MAX_DEMONSTRATIONS = 8


@pytest.fixture(scope="module")
def page(module_spawn, tmp_path_factory):
    url = start_graph(module_spawn, tmp_path_factory.mktemp("console"), **MISTAKE_LAUNCH)
    with open_tabs(url) as (tab,):
        tab.click("#new-scene")
        yield tab


def the_library_asks_about(demonstrations) -> str:
    """
    Return what the robust strategy asks first after ``demonstrations``.

    ``demonstrations`` is [(scene, assignment)]; "" when it asks nothing (the test's
    precondition, from the library alone).
    """
    from pbd_learner.demonstration_store import DemonstrationStore
    from pbd_learner.learning_session import LearningSession
    from pbd_sim.matching_task import PAPER_TASK, demonstration_record

    session = LearningSession(DemonstrationStore(":memory:"), "robust")
    for scene, assignment in demonstrations:
        r = demonstration_record(scene, PAPER_TASK, assignment)
        session.add_demonstration(r["demonstration_id"], r["features"], r["instances"],
                                  r["labels"], blocks=r["blocks"], places=r["places"])
    q = session.question
    return "" if q is None else f"{q.demonstration_id}/{q.block_id}"


def judge_by_the_rule(page, n: int) -> bool:
    """
    Judge the shown execution with the rule; True when it was right.

    Once the proposal for model ``n`` is on the page (so the next scene is that
    proposal).
    """
    from pbd_sim.matching_task import PAPER_TASK, judge

    shown = page.execution_to_judge()
    # proposal-<the proposer's token>-<n>
    page.wait(lambda: re.search(rf"proposal-[0-9a-z]{{6}}-{n:03d} \(next scene\)",
                                page.text("#proposal")),
              f"the proposal after {n} demonstrations")
    right = all(ok for _, ok, _ in judge(shown["scene"], PAPER_TASK, shown["placements"]))
    page.click("#judge-correct" if right else "#judge-wrong")
    page.wait(lambda: f"{shown['id']} judged {'correct' if right else 'wrong'}" in page.message(),
              "the verdict accepted")
    return right


def test_the_robot_asks_about_a_misclick_and_learns_after_the_answer(page):
    from pbd_sim.matching_task import PAPER_TASK, demonstrate

    true_subset = set(PAPER_TASK.relevant_features)
    made = []          # (scene, assignment) as demonstrated
    for n in range(1, MAX_DEMONSTRATIONS + 1):
        page.wait(lambda: page.phase() == "demonstrating", f"scene {n}")
        scene = page.shown_scene()
        assignment = demonstrate(scene, PAPER_TASK)
        if n == MISTAKE_AT:
            block, wrong = misclick(scene, assignment)
            assignment[block] = wrong
            demo_id = f"demo-{scene.scene_id}"
            assert the_library_asks_about(made + [(scene, assignment)]) == \
                f"{demo_id}/{block}", (f"on these scenes ({[s.scene_id for s, _ in made]}, "
                                       f"{scene.scene_id}) the robust strategy would not ask "
                                       f"about {block} -> {wrong}; see the module docstring")
        made.append((scene, assignment))
        assert page.demonstrate(assignment) == f"demo-{scene.scene_id}"
        page.wait(lambda: page.demonstrations() == n, f"the model after demonstration {n}")
        if n == MISTAKE_AT:
            # The robot asks before it acts: the question names the block and the demonstration.
            q = page.wait(page.question, "the robot's question")
            assert f"In demonstration {demo_id} you put {block} on {wrong}" in q["text"], q
            assert q["text"].endswith("Was that a mistake?")
            assert q["answers"] == ["mistake", "intended", "skip"]
            assert page.phase() == "waiting" and f"waits for your answer to {q['id']}" in \
                page.text("#strategy")
            suspect = page.wait(lambda: page.history()[demo_id]["placements"][block],
                                "the suspected placement in the history")
            assert suspect["suspected"] and suspect["place"] == wrong, suspect
            page.click("#answer-mistake")
            # the console's words, then the learner's reply naming the placement
            page.wait(lambda: page.message().startswith(f"{q['id']} answered mistake: ")
                      and f"{block} of {demo_id}" in page.message(), "the answer accepted")
            page.wait(lambda: page.question() is None, "no question left open")
            page.wait(lambda: "(you said: mistake)" in
                      page.history()[demo_id]["placements"][block]["text"],
                      "the answer in the history")
        else:
            assert page.question() is None
        right = judge_by_the_rule(page, n)
        if right and set(page.subset()) == true_subset:
            break
    else:
        pytest.fail(f"not learned in {MAX_DEMONSTRATIONS} demonstrations")
    assert n == MISTAKE_AT, f"learned after {n} demonstrations, the library says {MISTAKE_AT}"
    assert "has learned the task" in page.message()
    assert page.text("#train") == "100 %"


def test_retract_and_restore_a_demonstration_from_the_history(page):
    from pbd_sim.matching_task import PAPER_TASK, demonstrate

    while len(page.history()) < 2:   # run alone: teach two demonstrations first
        page.wait(lambda: page.phase() == "demonstrating", "a scene")
        n = len(page.history()) + 1
        page.demonstrate(demonstrate(page.shown_scene(), PAPER_TASK))
        page.wait(lambda: page.demonstrations() == n, f"the model after demonstration {n}")
        judge_by_the_rule(page, n)
    page.wait(lambda: page.phase() != "waiting", "the robot done")
    first = next(iter(page.history()))
    count = page.demonstrations()
    entry = f'#demonstrations li[data-demonstration="{first}"]'
    assert page.history()[first]["buttons"] == ["Retract"]

    page.click(f"{entry} > button.retract")
    page.wait(lambda: f"{first} retracted" in page.message(), "the retraction accepted")
    shown = page.wait(lambda: (lambda d: d if d["retracted"] else None)(page.history()[first]),
                      "the demonstration shown retracted")
    assert shown["struck"] and shown["buttons"] == ["Restore"]
    page.wait(lambda: page.demonstrations() == count - 1, "one demonstration fewer in the model")

    page.click(f"{entry} > button.restore")
    page.wait(lambda: f"{first} restored" in page.message(), "the restoration accepted")
    shown = page.wait(lambda: (lambda d: d if not d["retracted"] else None)(page.history()[first]),
                      "the demonstration shown again")
    assert not shown["struck"] and shown["buttons"] == ["Retract"]
    page.wait(lambda: page.demonstrations() == count, "the demonstration counted again")
