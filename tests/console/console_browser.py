"""
Helpers for driving the teaching console in the system's headless Chromium (Selenium).

Used by the test_console_*.py browser tests and make_screenshots.py. The graph is started the way a
user starts it, ``pbd launch pbd_sim console.launch.yaml`` (world, observer, learner,
executor, console), as one child process; the console's port is chosen by the system
(``port:=0``) and read from its "teaching console: URL" line.

The instructor's knowledge (the hidden rule) comes from :mod:`pbd_sim.matching_task`
and is applied to what the page shows: the attributes written into each block and
place card (``data-attributes``) and the execution's scene and placements.
"""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
import re
import tempfile
import time

REPO = Path(__file__).resolve().parents[2]
PBD = REPO / "ros2_ws" / "install" / "pbd_tools" / "lib" / "pbd_tools" / "pbd"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync")


def launch_command(database: Path, *, seed: int = 1, strategy: str = "exact",
                   use_arm: bool = False, speed: float = 0.0,
                   perception: bool = False, camera_noise: str = "realistic",
                   low_confidence: float = 0.9) -> list[str]:
    """
    Build the ``pbd launch`` command of the console graph on a free port.

    The robot moves blocks by hand unless ``use_arm``; ``speed`` runs the world's physics
    at that multiple of real time (0: as fast as it can). Without ``perception`` no
    perception node and no camera (nothing rendered for it): only
    test_console_browser.py's camera test needs them.
    """
    return [str(PBD), "launch", "pbd_sim", "console.launch.yaml", "port:=0",
            f"use_arm:={str(use_arm).lower()}", f"speed:={speed}", f"seed:={seed}",
            f"strategy:={strategy}", f"database:={database}", "fresh_start:=true",
            f"perception:={str(perception).lower()}", f"camera_noise:={camera_noise}",
            f"low_confidence:={float(low_confidence)}"]


# The mistake scenario (test_console_mistakes.py says why): the console's scenes from
# seed 6, strategy robust, and in the third demonstration the first block on a wrong place.
MISTAKE_LAUNCH = {"seed": 6, "strategy": "robust"}
MISTAKE_AT = 3


def misclick(scene, assignment) -> tuple[str, str]:
    """
    Return the scenario's mistake in ``scene``: the first block, and a wrong place for it.

    The wrong place is the first place in scene order other than the one ``assignment``
    puts the block on.
    """
    block = scene.blocks[0].id
    return block, next(q.id for q in scene.places if q.id != assignment[block])


def start_graph(spawn, directory: Path, **launch) -> str:
    """
    Start the console graph; return the console's URL once it serves.

    The graph is started with ``spawn`` (the tests' ``module_spawn``) and
    :func:`launch_command` ``launch`` arguments.
    """
    assert CHROMIUM.exists() and CHROMEDRIVER.exists(), \
        "needs Debian's chromium and chromium-driver (scripts/bootstrap.sh installs them)"
    assert PBD.exists(), "build the workspace first (scripts/bootstrap.sh)"
    graph = spawn(launch_command(directory / "learner.sqlite3", **launch))
    # generous: seven Pythons start at once, on a machine the other test workers starve
    return console_url(graph.wait_for_output("teaching console: http", timeout=300))


@contextmanager
def open_tabs(url: str, count: int = 1):
    """``count`` tabs of headless Chromium on the console, each with its event stream live."""
    driver = start_browser()
    try:
        tabs = []
        for i in range(count):
            if i:
                driver.switch_to.new_window("tab")
            driver.get(url)
            tabs.append(ConsolePage(driver, driver.current_window_handle))
        for tab in tabs:
            tab.wait(lambda: tab.text("#connection") == "live", "the live event stream")
        yield tabs
    finally:
        driver.quit()


def console_url(output: str) -> str:
    match = re.search(r"teaching console: (http://127\.0\.0\.1:\d+/)", output)
    if not match:
        raise AssertionError(f"no console URL in the output:\n{output}")
    return match[1]


def start_browser(width: int = 1400, height: int = 1000):
    """Start a Selenium driver for the system Chromium (never a downloaded browser)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tempfile.mkdtemp(prefix='pbd-chromium-')}")
    options.add_argument(f"--window-size={width},{height}")
    return webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)


class ConsolePage:
    """One browser tab showing the console; every wait is bounded."""

    # Each wait ends as soon as its condition holds; the bound only says when to give up,
    # generous because four test workers on two cores can starve the graph for minutes.
    def __init__(self, driver, handle: str, timeout: float = 300.0):
        self.driver, self.handle, self.timeout = driver, handle, timeout

    def focus(self) -> "ConsolePage":
        if self.driver.current_window_handle != self.handle:
            self.driver.switch_to.window(self.handle)
        return self

    def wait(self, condition, what: str, timeout: float | None = None):
        """Poll ``condition()`` (in this tab) until it is truthy; its value."""
        self.focus()
        end = time.monotonic() + (timeout or self.timeout)
        last_error = None
        while time.monotonic() < end:
            try:
                value = condition()
                if value:
                    return value
            except Exception as err:  # noqa: BLE001 - a page mid-update; retried
                last_error = err
            time.sleep(0.1)
        raise AssertionError(f"{what} did not show within {timeout or self.timeout} s "
                             f"(last error: {last_error}); page message: {self.message()!r}, "
                             f"phase: {self.attribute('body', 'data-phase')!r}")

    # ------------------------------------------------------------- reading the page
    def css(self, selector: str):
        from selenium.webdriver.common.by import By
        return self.focus().driver.find_elements(By.CSS_SELECTOR, selector)

    def text(self, selector: str) -> str:
        return self.js("const e = document.querySelector(arguments[0]); "
                       "return e ? e.innerText : '';", selector)

    def attribute(self, selector: str, name: str) -> str | None:
        return self.js("const e = document.querySelector(arguments[0]); "
                       "return e ? e.getAttribute(arguments[1]) : null;", selector, name)

    def message(self) -> str:
        return self.text("#message")

    def phase(self) -> str | None:
        return self.attribute("body", "data-phase")

    def scene_id(self) -> str:
        return self.text("#scene-id").split(" ")[0]

    def js(self, script: str, *args):
        """Run ``script`` in the page; one call reads the page between two renders."""
        return self.focus().driver.execute_script(script, *args)

    def shown_scene(self):
        """Read the scene the cards show, as a matching_task.Scene."""
        from pbd_sim.matching_task import Scene, SceneObject

        cards = self.js("""return ['#blocks', '#places'].map(s =>
            [...document.querySelectorAll(s + ' .card')]
            .map(c => [c.dataset.id, JSON.parse(c.dataset.attributes)]));""")
        return Scene(self.scene_id(), 0,
                     tuple(SceneObject(i, "block", a) for i, a in cards[0]),
                     tuple(SceneObject(i, "place", a) for i, a in cards[1]))

    def seen(self) -> dict:
        """Read what the robot sees as the page shows it: frame, boxes, readings, marks."""
        return self.js("""const img = document.getElementById('camera-img');
            return {frame: img.getAttribute('src'), loaded: img.complete && img.naturalWidth,
                    boxes: [...document.querySelectorAll('#boxes .box')].map(b =>
                        [b.dataset.id, b.classList.contains('low')]),
                    readings: [...document.querySelectorAll('#seen li')].map(li =>
                        [li.dataset.id, [...li.querySelectorAll('.reading')].map(r =>
                            [r.dataset.attribute, r.classList.contains('low'),
                             r.textContent])]),
                    uncertain: document.getElementById('uncertain').hidden ? null
                        : document.getElementById('uncertain').textContent};""")

    def moves(self) -> list[tuple[str, str]]:
        return [tuple(m) for m in self.js(
            "return [...document.querySelectorAll('#moves li')]"
            ".map(li => [li.dataset.block, li.dataset.place]);")]

    def subset(self) -> list[str]:
        return self.js("return [...document.querySelectorAll('#subset tbody tr')]"
                       ".map(tr => tr.dataset.feature);")

    def demonstrations(self) -> int:
        return int(self.text("#demos") or 0)

    def question(self) -> dict | None:
        """Read the robot's open question as the page shows it: id, text, answer buttons."""
        return self.js("""const q = document.getElementById('question');
            if (!q.dataset.question) return null;
            return {id: q.dataset.question, text: q.querySelector('.question-text').textContent,
                    answers: [...q.querySelectorAll('button')].map(b => b.dataset.answer)};""")

    def history(self) -> dict:
        """
        Read the demonstration list in page order.

        It maps id -> {retracted, struck (drawn struck through), buttons,
        placements: block -> {place, suspected, text}}.
        """
        # pairs, not an object: WebDriver hands objects back with their keys sorted
        return dict(self.js("""const out = [];
            for (const li of document.querySelectorAll('#demonstrations li.demonstration')) {
              const title = li.querySelector('.demo-title');
              out.push([li.dataset.demonstration, {
                retracted: li.classList.contains('retracted'),
                struck: getComputedStyle(title).textDecorationLine.includes('line-through'),
                buttons: [...li.querySelectorAll(':scope > button')].map(b => b.textContent),
                placements: Object.fromEntries([...li.querySelectorAll('li.placement')].map(p =>
                  [p.dataset.block, {place: p.dataset.place,
                                     suspected: p.classList.contains('suspected'),
                                     text: p.textContent}]))}]);
            }
            return out;"""))

    def corrections(self) -> dict[str, str]:
        return dict(self.js("return [...document.querySelectorAll('#corrections li')]"
                            ".map(li => [li.dataset.block, li.dataset.place]);"))

    def execution(self) -> dict | None:
        """Read the execution panel: id, scene, the robot's placements and the verdict text."""
        from pbd_sim.matching_task import Scene, SceneObject

        shown = self.js("""const p = document.getElementById('current-execution');
            if (!p) return null;
            const v = p.querySelector('.verdict');
            return {id: p.dataset.execution, scene: JSON.parse(p.dataset.scene || 'null'),
                    placements: [...p.querySelectorAll('table.placements tr')]
                      .map(tr => [tr.dataset.block, tr.dataset.place]),
                    verdict: v ? v.textContent : '',
                    pictures: [...p.querySelectorAll('.exec-pictures img')].map(i => i.src)};""")
        if shown is None:
            return None
        raw = shown["scene"]
        shown["scene"] = None if raw is None else Scene(
            "shown", 0,
            tuple(SceneObject(b["id"], "block", b["attributes"]) for b in raw["blocks"]),
            tuple(SceneObject(q["id"], "place", q["attributes"]) for q in raw["places"]))
        shown["placements"] = {b: q or None for b, q in shown["placements"]}
        return shown

    # ------------------------------------------------------------- acting on the page
    def click(self, selector: str) -> None:
        """Click the element; retried while a re-render replaces it (stale element)."""
        self.wait(lambda: self.css(selector)[0].click() or True, f"a click on {selector}")

    def post_from_page(self, action: str, body: dict) -> None:
        """Send what a tampered page would: the page's own post() with arbitrary input."""
        self.focus().driver.execute_script("post(arguments[0], arguments[1]);", action, body)

    def move(self, block: str, place: str) -> None:
        """Click the block's card, then the place's card; wait until the move is listed."""
        before = len(self.moves())
        if not self.css(f'#blocks .card.selected[data-id="{block}"]'):
            self.click(f'#blocks .card[data-id="{block}"]')
        self.wait(lambda: self.css(f'#blocks .card.selected[data-id="{block}"]'),
                  f"{block} selected")
        self.click(f'#places .card[data-id="{place}"]')
        self.wait(lambda: len(self.moves()) == before + 1 and self.moves()[-1] == (block, place),
                  f"move {block} -> {place} listed")

    def move_on_picture(self, block: str, place: str) -> None:
        """Click the block's spot on the world's picture, then the place's spot."""
        before = len(self.moves())
        self.click(f'#hotspots .spot.block[data-id="{block}"]')
        self.wait(lambda: self.css(f'#hotspots .spot.block.selected[data-id="{block}"]'),
                  f"{block} selected on the picture")
        self.click(f'#hotspots .spot.place[data-id="{place}"]')
        self.wait(lambda: len(self.moves()) == before + 1 and self.moves()[-1] == (block, place),
                  f"move {block} -> {place} listed")

    def move_by_drag(self, block: str, place: str) -> None:
        """Drag the block's card onto the place's card; wait until the move is listed."""
        before = len(self.moves())
        self.drag(block, place)
        self.wait(lambda: len(self.moves()) == before + 1 and self.moves()[-1] == (block, place),
                  f"dragged move {block} -> {place} listed")

    def demonstrate(self, assignment) -> str:
        """
        Put every block where ``assignment`` says by clicking, press Finish.

        Returns the id of the demonstration the observer made.
        """
        scene_id = self.scene_id()
        for block, place in assignment.items():
            self.move(block, place)
        self.click("#finish")
        self.wait(lambda: f"demonstration demo-{scene_id} sent" in self.message(),
                  "Finish accepted")
        return f"demo-{scene_id}"

    def execution_to_judge(self) -> dict:
        """
        Wait for the robot's execution (see :meth:`execution`) and return it.

        That is once the page shows it, unjudged, with both pictures.
        """
        self.wait(lambda: self.phase() == "judging", "an execution to judge")
        return self.wait(lambda: (lambda e: e if e and e["scene"] and len(e["pictures"]) == 2
                                  and not e["verdict"] else None)(self.execution()),
                         "the execution panel with its pictures")

    def correct(self, block: str, place: str, drag: bool = False) -> None:
        """
        Mark where a block of the robot's execution belongs.

        Drag its card onto the place's card, or click one, then the other; wait until the
        correction is listed.
        """
        if drag:
            self.drag(block, place)
        else:
            self.click(f'#blocks .card[data-id="{block}"]')
            self.wait(lambda: self.css(f'#blocks .card.selected[data-id="{block}"]'),
                      f"{block} selected")
            self.click(f'#places .card[data-id="{place}"]')
        self.wait(lambda: self.corrections().get(block) == place,
                  f"correction {block} -> {place} listed")

    def drag(self, block: str, place: str) -> None:
        """
        Drag the block's card onto the place's card.

        The page's drag and drop handlers are fed the events a browser sends: WebDriver
        cannot perform native HTML5 drags.
        """
        self.wait(lambda: self.js("""
            const src = document.querySelector('#blocks .card[data-id="' + arguments[0] + '"]');
            const dst = document.querySelector('#places .card[data-id="' + arguments[1] + '"]');
            if (!src || !dst || src.getAttribute('draggable') !== 'true') return false;
            const dt = new DataTransfer();
            src.dispatchEvent(new DragEvent('dragstart', {dataTransfer: dt, bubbles: true}));
            dst.dispatchEvent(new DragEvent('dragover',
                                            {dataTransfer: dt, bubbles: true, cancelable: true}));
            dst.dispatchEvent(new DragEvent('drop',
                                            {dataTransfer: dt, bubbles: true, cancelable: true}));
            return true;""", block, place), f"drag of {block}")
