"""
End to end: the person corrects the robot's execution on the page before pressing Wrong.

The real graph (``pbd launch pbd_sim console.launch.yaml``, strategy ``exact``, the
console's seed 1) and headless Chromium. After the first demonstration (scene-seed1,
taught by the rule) the robot's first execution is wrong on this seed (the library's
replay says so, and the test asserts it from what the page shows). The person drags a
misplaced block onto the place it belongs on, clears that, and clicks each misplaced
block, then its place; Correct is then refused, Wrong sends the corrections with the
verdict, and the page shows the
executor's correction demonstration ``correction-exec-<token>-1`` in the history, the model's
demonstration count up by one, and the robot's next execution of what it learnt.
"""
from __future__ import annotations

from pathlib import Path
import re
import sys

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from console_browser import open_tabs, start_graph  # noqa: E402


@pytest.fixture(scope="module")
def page(module_spawn, tmp_path_factory):
    url = start_graph(module_spawn, tmp_path_factory.mktemp("console"))
    with open_tabs(url) as (tab,):
        yield tab


def test_misplaced_blocks_are_corrected_on_the_page_and_sent_with_wrong(page):
    from pbd_sim.matching_task import PAPER_TASK, demonstrate

    page.click("#new-scene")
    page.wait(lambda: page.phase() == "demonstrating", "the first scene")
    page.demonstrate(demonstrate(page.shown_scene(), PAPER_TASK))
    shown = page.execution_to_judge()
    exec_id, robot = shown["id"], shown["placements"]
    right = demonstrate(shown["scene"], PAPER_TASK)
    misplaced = [b for b in right if robot[b] != right[b]]
    # the executor's first execution (ids exec-<token>-<n>, the token its process's)
    assert re.fullmatch(r"exec-[a-z0-9]{6}-1", exec_id), exec_id
    assert misplaced, f"the robot was right on seed 1: {robot}"
    # the cards show the execution's scene with where the robot put each block
    block = misplaced[0]
    assert page.text(f'#blocks .card[data-id="{block}"] .where').startswith(
        f"robot: {robot[block] or 'stays'}")

    # Bad corrections are refused with a sentence and nothing is listed.
    page.post_from_page("correct", {"execution_id": exec_id, "block": "b9", "place": right[block]})
    page.wait(lambda: "there is no block 'b9'" in page.message(), "refusal of an unknown block")
    page.post_from_page("correct", {"execution_id": exec_id, "block": block, "place": "p9"})
    page.wait(lambda: "there is no place 'p9'" in page.message(), "refusal of an unknown place")
    assert page.corrections() == {}

    # Drag a misplaced block to where it belongs; Clear takes it back; then click each
    # misplaced block and its place.
    page.correct(block, right[block], drag=True)
    page.click("#clear-corrections")
    page.wait(lambda: page.corrections() == {}, "the corrections cleared")
    for b in misplaced:
        page.correct(b, right[b])
    assert page.corrections() == {b: right[b] for b in misplaced}
    assert f"belongs on {right[block]}" in page.text(f'#blocks .card[data-id="{block}"] .where')

    page.click("#judge-correct")
    page.wait(lambda: f"cannot judge {exec_id} correct: you moved {block} to {right[block]}"
              in page.message(), "refusal of Correct with corrections pending")
    count = page.demonstrations()
    page.click("#judge-wrong")
    page.wait(lambda: f"{exec_id} judged wrong; {len(misplaced)} correction" in page.message()
              and f"sent as correction-{exec_id}" in page.message(),
              "the verdict with its corrections accepted")

    # The learner learnt from the correction demonstration; the robot executes again.
    correction = page.wait(lambda: page.history().get(f"correction-{exec_id}"),
                           "the correction in the demonstration history")
    assert {b: p["place"] for b, p in correction["placements"].items()} == \
        {b: right[b] for b in misplaced}
    assert f"correction-{exec_id} by correction" in page.text(
        f'#demonstrations li[data-demonstration="correction-{exec_id}"] .demo-title')
    page.wait(lambda: page.demonstrations() == count + 1, "the correction counted")
    assert page.execution_to_judge()["id"] == exec_id[:-1] + "2"
