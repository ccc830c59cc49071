"""
Teach the robot by hand: start the graph with the teaching console and open its page.

Runs pbd_sim's console.launch.yaml (world, observer, learner, proposer, executor, console; no
scripted instructor) with the ``pbd launch`` runner, prints the console's URL once it
answers and opens it in a web browser when a display is available. Ctrl-C stops it.
Each run is a fresh teaching session (its store in ~/.ros/pbd/sessions/ID/, its id
printed); --session ID resumes one with its demonstrations (pbd sessions lists them).

    ./pbd teach                       http://127.0.0.1:8080/
    ./pbd teach --port 8090 --strategy exact --no-browser
    ./pbd teach --session 20261217-051400-k3x9q2
    ./pbd --namespace robot2 teach --port 8081   the graph in /robot2/pbd, beside another
"""
from __future__ import annotations

import os
import sys
import threading
import time
import urllib.error
import urllib.request
import webbrowser

from pbd_tools.api import find_launch_file, UsageError
from pbd_tools.launch_file import LaunchFileError, parse_launch_file, with_graph_namespace
from pbd_tools.process_group import ProcessGroup
from pbd_tools.session_folders import session_id_refusal
from pbd_tools.stop_signal import StopSignal


def add_arguments(parser) -> None:
    parser.add_argument("--port", type=int, default=8080,
                        help="HTTP port of the console on 127.0.0.1 (default 8080)")
    parser.add_argument("--task", default="task1",
                        help="matching rule the world samples scenes for (default task1)")
    # robust by default: a person teaching by hand misplaces blocks, and robust is the
    # strategy that suspects a misplaced block and asks about it (the scripted demo keeps
    # the paper's strategy, which it reproduces)
    parser.add_argument("--strategy", default="robust", help="learning strategy (default robust)")
    parser.add_argument("--seed", type=int, default=1,
                        help="seed of the console's scenes (default 1)")
    parser.add_argument("--no-arm", action="store_true",
                        help="the robot moves blocks directly instead of with the arm (faster)")
    parser.add_argument("--gui", action="store_true", help="also open the pybullet GUI window")
    parser.add_argument("--no-browser", action="store_true", help="only print the URL")
    parser.add_argument("--session", metavar="ID",
                        help="resume this teaching session (default: a fresh one)")
    parser.add_argument("--wait", type=float, default=120.0, metavar="SECONDS",
                        help="how long to wait for the page to answer (default 120)")


def wait_for_page(url: str, timeout: float, stop) -> bool:
    """
    Return True once ``url`` answers HTTP.

    False after ``timeout`` seconds or when ``stop`` is set.
    """
    end = time.monotonic() + timeout
    while time.monotonic() < end and not stop.is_set():
        try:
            with urllib.request.urlopen(url + "api/state", timeout=2):
                return True
        except (urllib.error.URLError, OSError):
            stop.wait(0.5)
    return False


def main(args) -> int:
    if not 0 < args.port < 65536:
        print(f"pbd teach: --port must be 1..65535, not {args.port}", file=sys.stderr)
        return 2
    arguments = {"port": str(args.port), "task": args.task, "strategy": args.strategy,
                 "seed": str(args.seed), "use_arm": "false" if args.no_arm else "true",
                 "gui": "true" if args.gui else "false"}
    if args.session:
        reason = session_id_refusal(args.session)
        if reason:
            print(f"pbd teach: --session: {reason}", file=sys.stderr)
            return 2
        arguments["session"] = args.session
    try:
        description = parse_launch_file(find_launch_file("pbd_sim", "console.launch.yaml"),
                                        with_graph_namespace(arguments))
    except (UsageError, LaunchFileError) as err:
        print(f"pbd teach: {err}", file=sys.stderr)
        return 2
    url = f"http://127.0.0.1:{args.port}/"
    group = ProcessGroup(description.processes)
    session = description.configuration["session"]
    group.say(f"teaching session {session} (resume it with: pbd teach --session {session})")
    with StopSignal() as stop:
        def announce():
            if not wait_for_page(url, args.wait, stop):
                if not stop.is_set():
                    group.say(f"the console did not answer at {url} within {args.wait:.0f} s")
                return
            group.say(f"teaching console ready: {url}")
            if not args.no_browser and (os.environ.get("DISPLAY")
                                        or os.environ.get("WAYLAND_DISPLAY")):
                webbrowser.open(url)

        threading.Thread(target=announce, daemon=True).start()
        return group.run(stop)
