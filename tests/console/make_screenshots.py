"""
Make the console's screenshots in docs/console.md from a real run.

    source scripts/env.sh && python tests/console/make_screenshots.py [--out docs/images]

Starts the console graph (``pbd launch pbd_sim console.launch.yaml``) in a ROS domain of
its own with the mistake scenario of test_console_mistakes.py (seed 6, strategy robust,
a misclick in the third demonstration), opens the page in headless Chromium, teaches
task1 by clicking and writes

    console-demonstrate.png   a demonstration half done (a block selected, moves listed)
    console-execution.png     the robot's execution of the first model, to be judged, with
                              a misplaced block dragged to where it belongs (then cleared:
                              the run stays the scenario's)
    console-question.png      the robot asks about the misclick before it acts
    console-learned.png       the execution judged correct, with the final model and the
                              demonstrations (the misclick answered "mistake")

Deterministic: the console's scenes come from seed 6 and the robot's proposals, the
executor's from its seed.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "peers"))
from console_browser import (console_url, ConsolePage, launch_command, misclick,  # noqa: E402
                             MISTAKE_AT, MISTAKE_LAUNCH, REPO, start_browser)
from ros_domains import claim_ros_domain  # noqa: E402  (the test suite's domain locks)


def screenshot(driver, path: Path) -> None:
    """Take the whole page from its top (clicks may have scrolled it)."""
    driver.execute_script("window.scrollTo(0, 0)")
    driver.save_screenshot(str(path))


def main() -> int:
    from pbd_sim.matching_task import PAPER_TASK, demonstrate, judge

    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "docs" / "images"))
    parser.add_argument("--max-demonstrations", type=int, default=8)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_DOMAIN_ID"] = str(claim_ros_domain())
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    work = Path(tempfile.mkdtemp(prefix="pbd-console-shots-"))
    log = open(work / "graph.log", "wb")
    graph = subprocess.Popen(launch_command(work / "learner.sqlite3", **MISTAKE_LAUNCH),
                             stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    driver = None
    shots = []

    def shoot(name: str) -> None:
        page.wait(lambda: driver.execute_script(
            "return [...document.images].every(i => i.complete && i.naturalWidth > 0)"),
            "the pictures loaded")
        screenshot(driver, out / name)
        shots.append(name)

    try:
        end = time.monotonic() + 120
        while time.monotonic() < end and graph.poll() is None:
            text = (work / "graph.log").read_text(errors="replace")
            if "teaching console: http" in text:
                url = console_url(text)
                break
            time.sleep(0.2)
        else:
            raise SystemExit(f"the console did not start; see {work / 'graph.log'}")
        driver = start_browser(1400, 1700)
        driver.get(url)
        page = ConsolePage(driver, driver.current_window_handle)
        page.wait(lambda: page.text("#connection") == "live", "the event stream")
        page.click("#new-scene")
        for n in range(1, args.max_demonstrations + 1):
            page.wait(lambda: page.phase() == "demonstrating", "a scene to demonstrate")
            scene = page.shown_scene()
            assignment = demonstrate(scene, PAPER_TASK)
            if n == MISTAKE_AT:
                block, wrong = misclick(scene, assignment)
                assignment[block] = wrong
            moves = list(assignment.items())
            if n == 1:
                for block, place in moves[:-1]:
                    page.move(block, place)
                page.click(f'#blocks .card[data-id="{moves[-1][0]}"]')
                page.wait(lambda: page.css("#blocks .card.selected"), "a selected block")
                shoot("console-demonstrate.png")
                page.move(*moves[-1])
                page.click("#finish")
            else:
                page.demonstrate(assignment)
            if n == MISTAKE_AT:
                page.wait(page.question, "the robot's question")
                page.wait(lambda: any(p["suspected"] for d in page.history().values()
                                      for p in d["placements"].values()),
                          "the suspect in the history")
                shoot("console-question.png")
                page.click("#answer-mistake")
            shown = page.execution_to_judge()
            page.wait(lambda: re.search(rf"proposal-[0-9a-z]{{6}}-{n:03d}",
                                        page.text("#proposal")), "the proposal")
            right_places = demonstrate(shown["scene"], PAPER_TASK)
            misplaced = [b for b in right_places if shown["placements"][b] != right_places[b]]
            if n == 1 and misplaced:
                page.correct(misplaced[0], right_places[misplaced[0]], drag=True)
                shoot("console-execution.png")
                page.click("#clear-corrections")
                page.wait(lambda: page.corrections() == {}, "the corrections cleared")
            right = all(ok for _, ok, _ in judge(shown["scene"], PAPER_TASK, shown["placements"]))
            page.click("#judge-correct" if right else "#judge-wrong")
            page.wait(lambda: "judged" in page.message(), "the verdict")
            if right:
                shoot("console-learned.png")
                print(f"learned after {n} demonstrations; subset {page.subset()}")
                break
        for name in shots:
            print(f"wrote {out / name}")
        return 0 if len(shots) == 4 else 1
    finally:
        if driver is not None:
            driver.quit()
        graph.send_signal(signal.SIGINT)
        try:
            graph.wait(30)
        except subprocess.TimeoutExpired:
            graph.kill()
        log.close()


if __name__ == "__main__":
    sys.exit(main())
