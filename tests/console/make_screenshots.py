"""Make the README's screenshots of the teaching console from a real run.

    source scripts/env.sh && python tests/console/make_screenshots.py [--out docs/images]

Starts the console graph (``pbd launch pbd_sim console.launch.yaml``) in a ROS domain of
its own, opens the page in headless Chromium, teaches task1 by clicking like
test_console_browser.py and writes

    console-demonstrate.png   a demonstration half done (a block selected, moves listed)
    console-execution.png     the robot's execution of the first model, to be judged
    console-learned.png       the execution judged correct, with the final model

Deterministic: the console's scenes come from seed 1, the executor's from its seed.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from console_browser import REPO, ConsolePage, console_url, launch_command, start_browser  # noqa: E402


def screenshot(driver, path: Path) -> None:
    """The whole page from its top (clicks may have scrolled it)."""
    driver.execute_script("window.scrollTo(0, 0)")
    driver.save_screenshot(str(path))


def claim_domain() -> int:
    """A ROS domain locked for this process (the test suite's own mechanism)."""
    spec = importlib.util.spec_from_file_location("pbd_tests_conftest", REPO / "tests" / "conftest.py")
    conftest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conftest)
    return conftest._claim_ros_domain()


def main() -> int:
    from pbd_sim.matching_task import PAPER_TASK, demonstrate, judge

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "docs" / "images"))
    parser.add_argument("--max-demonstrations", type=int, default=12)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    work = Path(tempfile.mkdtemp(prefix="pbd-console-shots-"))
    log = open(work / "graph.log", "wb")
    graph = subprocess.Popen(launch_command(work / "learner.sqlite3"), stdout=log,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    driver = None
    try:
        page = None
        import time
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
        shots = []
        for n in range(1, args.max_demonstrations + 1):
            page.wait(lambda: page.phase() == "demonstrating", "a scene to demonstrate")
            moves = list(demonstrate(page.shown_scene(), PAPER_TASK).items())
            for block, place in moves[:-1] if n == 1 else moves:
                page.move(block, place)
            if n == 1:
                page.click(f'#blocks .card[data-id="{moves[-1][0]}"]')
                page.wait(lambda: page.css("#blocks .card.selected"), "a selected block")
                screenshot(driver, out / "console-demonstrate.png")
                shots.append("console-demonstrate.png")
                page.move(*moves[-1])
            page.click("#finish")
            page.wait(lambda: page.phase() == "judging", "the robot's execution")
            shown = page.wait(lambda: (lambda e: e if e and e["scene"] and len(e["pictures"]) == 2
                                       else None)(page.execution()), "the execution panel")
            page.wait(lambda: driver.execute_script(
                "return [...document.images].every(i => i.complete && i.naturalWidth > 0)"),
                "the pictures loaded")
            if n == 1:
                screenshot(driver, out / "console-execution.png")
                shots.append("console-execution.png")
            right = all(ok for _, ok, _ in judge(shown["scene"], PAPER_TASK, shown["placements"]))
            page.click("#judge-correct" if right else "#judge-wrong")
            page.wait(lambda: "judged" in page.message(), "the verdict")
            if right:
                page.wait(lambda: driver.execute_script(
                    "return [...document.images].every(i => i.complete && i.naturalWidth > 0)"),
                    "the pictures loaded")
                screenshot(driver, out / "console-learned.png")
                shots.append("console-learned.png")
                print(f"learned after {n} demonstrations; subset {page.subset()}")
                break
        for name in shots:
            print(f"wrote {out / name}")
        return 0 if "console-learned.png" in shots else 1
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
