"""
End to end: the robot's execution shows as a progress line, and Stop cancels it.

The real graph (``pbd launch pbd_sim console.launch.yaml``, the robot with the arm and
the world at half real-time pace, ``speed:=0.5``, so that an execution lasts some seconds a
block, as a real arm's does, and Stop comes while it runs) and headless Chromium. Stop with
nothing running is refused with a sentence. After the first demonstration the page shows
"Executing exec-<token>-1: block i of 5, ..." from the executor's action feedback; Stop cancels
the execution, which ends after the current block: the report on the page says
"canceled after i/5 blocks", lists only those blocks, and the progress line is gone.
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
    url = start_graph(module_spawn, tmp_path_factory.mktemp("console"), use_arm=True, speed=0.5)
    with open_tabs(url) as (tab,):
        yield tab


def test_progress_appears_and_stop_cancels_after_the_current_block(page):
    from pbd_sim.matching_task import PAPER_TASK, demonstrate

    page.click("#stop")
    page.wait(lambda: "nothing to stop: the robot is not executing" in page.message(),
              "refusal of Stop with nothing running")
    page.click("#new-scene")
    page.wait(lambda: page.phase() == "demonstrating", "the first scene")
    page.demonstrate(demonstrate(page.shown_scene(), PAPER_TASK))

    # the executor's first execution (ids exec-<token>-<n>, the token its process's)
    first = re.compile(r"Executing (exec-[a-z0-9]{6}-1): block ")
    line = page.wait(lambda: (lambda t: t if first.match(t) else "")(
        page.text("#progress")), "the progress line", timeout=300)
    assert " of 5, " in line, line
    exec_id = first.match(line).group(1)
    page.click("#stop")
    page.wait(lambda: f"stopping {exec_id} after the current block" in page.message(),
              "Stop accepted")
    shown = page.wait(lambda: (lambda e: e if e and e["id"] == exec_id else None)(
        page.execution()), "the canceled execution", timeout=300)
    done = len(shown["placements"])
    assert 1 <= done < 5, shown["placements"]
    assert f"canceled after {done}/5 blocks" in page.text("#current-execution")
    page.wait(lambda: page.text("#progress") == "(the robot is not moving)",
              "the progress line gone")
    assert page.phase() == "judging"   # a stopped execution is judged like any other
