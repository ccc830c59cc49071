"""Helpers for driving the teaching console in the system's headless Chromium (Selenium).

Used by test_console_browser.py and make_screenshots.py. The graph is started the way a
user starts it, ``pbd launch pbd_sim console.launch.yaml`` (world, observer, learner,
executor, console), as one child process; the console's port is chosen by the system
(``port:=0``) and read from its "teaching console: URL" line.

The instructor's knowledge (the hidden rule) comes from :mod:`pbd_sim.matching_task`
and is applied to what the page shows: the attributes written into each block and
place card (``data-attributes``) and the execution's scene and placements.
"""
from __future__ import annotations

import re
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PBD = REPO / "ros2_ws" / "install" / "pbd_tools" / "lib" / "pbd_tools" / "pbd"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync")


def launch_command(database: Path, *, seed: int = 1, strategy: str = "exact") -> list[str]:
    """``pbd launch`` of the console graph on a free port, the robot moving blocks by hand."""
    return [str(PBD), "launch", "pbd_sim", "console.launch.yaml", "port:=0", "use_arm:=false",
            f"seed:={seed}", f"strategy:={strategy}", f"database:={database}", "fresh_start:=true"]


def console_url(output: str) -> str:
    match = re.search(r"teaching console: (http://127\.0\.0\.1:\d+/)", output)
    if not match:
        raise AssertionError(f"no console URL in the output:\n{output}")
    return match[1]


def start_browser(width: int = 1400, height: int = 1000):
    """A Selenium driver for the system Chromium (never a downloaded browser)."""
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

    def __init__(self, driver, handle: str, timeout: float = 120.0):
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
        return self.js("const e = document.querySelector(arguments[0]); return e ? e.innerText : '';",
                       selector)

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
        """The scene the cards show, as a matching_task.Scene."""
        from pbd_sim.matching_task import Scene, SceneObject

        cards = self.js("""return ['#blocks', '#places'].map(s => [...document.querySelectorAll(s + ' .card')]
            .map(c => [c.dataset.id, JSON.parse(c.dataset.attributes)]));""")
        return Scene(self.scene_id(), 0,
                     tuple(SceneObject(i, "block", a) for i, a in cards[0]),
                     tuple(SceneObject(i, "place", a) for i, a in cards[1]))

    def moves(self) -> list[tuple[str, str]]:
        return [tuple(m) for m in self.js(
            "return [...document.querySelectorAll('#moves li')].map(li => [li.dataset.block, li.dataset.place]);")]

    def subset(self) -> list[str]:
        return self.js("return [...document.querySelectorAll('#subset tbody tr')].map(tr => tr.dataset.feature);")

    def demonstrations(self) -> int:
        return int(self.text("#demos") or 0)

    def execution(self) -> dict | None:
        """The execution panel: id, scene, the robot's placements and the verdict text."""
        from pbd_sim.matching_task import Scene, SceneObject

        shown = self.js("""const p = document.getElementById('current-execution');
            if (!p) return null;
            const v = p.querySelector('.verdict');
            return {id: p.dataset.execution, scene: JSON.parse(p.dataset.scene || 'null'),
                    placements: [...p.querySelectorAll('table.placements tr')].map(tr => [tr.dataset.block, tr.dataset.place]),
                    verdict: v ? v.textContent : '',
                    pictures: [...p.querySelectorAll('.exec-pictures img')].map(i => i.src)};""")
        if shown is None:
            return None
        raw = shown["scene"]
        shown["scene"] = None if raw is None else Scene(
            "shown", 0, tuple(SceneObject(b["id"], "block", b["attributes"]) for b in raw["blocks"]),
            tuple(SceneObject(q["id"], "place", q["attributes"]) for q in raw["places"]))
        shown["placements"] = {b: q or None for b, q in shown["placements"]}
        return shown

    # ------------------------------------------------------------- acting on the page
    def click(self, selector: str) -> None:
        """Click the element; retried while a re-render replaces it (stale element)."""
        self.wait(lambda: self.css(selector)[0].click() or True, f"a click on {selector}")

    def post_from_page(self, action: str, body: dict) -> None:
        """What a tampered page would send: the page's own post() with arbitrary input."""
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
        """Drag the block's card onto the place's card (the page's drag and drop handlers,
        fed the events a browser sends; WebDriver cannot perform native HTML5 drags)."""
        before = len(self.moves())
        self.wait(lambda: self.js("""
            const src = document.querySelector('#blocks .card[data-id="' + arguments[0] + '"]');
            const dst = document.querySelector('#places .card[data-id="' + arguments[1] + '"]');
            if (!src || !dst || src.getAttribute('draggable') !== 'true') return false;
            const dt = new DataTransfer();
            src.dispatchEvent(new DragEvent('dragstart', {dataTransfer: dt, bubbles: true}));
            dst.dispatchEvent(new DragEvent('dragover', {dataTransfer: dt, bubbles: true, cancelable: true}));
            dst.dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));
            return true;""", block, place), f"drag of {block}")
        self.wait(lambda: len(self.moves()) == before + 1 and self.moves()[-1] == (block, place),
                  f"dragged move {block} -> {place} listed")
