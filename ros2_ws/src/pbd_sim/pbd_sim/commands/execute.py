"""
Have the robot execute a task model now (the executor's /pbd/execute_model action).

Without ``--revision`` the newest model is executed; ``--revision N`` names one the
learner published (see ``pbd echo /pbd/model``). Progress is printed as the feedback
arrives, one line per block and phase::

    pbd execute
    [1/5] b0 -> p2: approach
    ...
    [1/5] b0 -> p2: done, placed
    [2/5] b1 stays: done
    exec-k3x9q2-4 (model 3, scene scene-seed1004): 4/5 blocks placed; b1 stays: ...

Ctrl-C, like ``pbd cancel`` from another shell, cancels the execution: it stops after
the current block. Exit status: 0 when the execution ran to its end, 1 when it was
refused (an unknown revision, a model still waiting for an answer), failed or was
canceled (the reason is printed), 2 when no executor answered within --wait seconds.
"""
from __future__ import annotations

import sys

from action_msgs.msg import GoalStatus

from pbd_msgs.action import ExecuteModel
from pbd_tools import graph
from pbd_tools.api import cli_node, DISCOVERY_WAIT, run_action, ServiceUnavailable

EXIT_DONE, EXIT_REFUSED, EXIT_NO_EXECUTOR = 0, 1, 2
ENDS = {GoalStatus.STATUS_SUCCEEDED: "done", GoalStatus.STATUS_CANCELED: "canceled",
        GoalStatus.STATUS_ABORTED: "not executed"}


def add_arguments(parser) -> None:
    parser.add_argument("--revision", type=int, default=0, metavar="N",
                        help="the model revision to execute (default: the newest)")
    parser.add_argument("--wait", type=float, default=DISCOVERY_WAIT, metavar="SECONDS",
                        help="how long to wait for the executor to appear "
                             f"(default {DISCOVERY_WAIT:g})")
    parser.add_argument("--timeout", type=float, default=900.0, metavar="SECONDS",
                        help="cancel the execution if it has not ended by then (default 900)")


def progress_line(f) -> str:
    """One line of feedback: ``[i/n] block -> place: phase`` (``done`` says what happened)."""
    where = f"{f.block_id} -> {f.place_id}" if f.place_id else f"{f.block_id} stays"
    line = f"[{f.index}/{f.total}] {where}: {f.phase}"
    if f.phase == "done" and f.place_id:
        line += ", placed" if f.placement.moved else f", failed: {f.placement.error}"
    return line


def main(args) -> int:
    if args.revision < 0:
        print("pbd execute: --revision must be 0 (the newest) or a model's revision",
              file=sys.stderr)
        return EXIT_REFUSED
    with cli_node("execute", own_signals=True) as node:
        try:
            status, result = run_action(
                node, ExecuteModel, graph.EXECUTE_MODEL.path,
                ExecuteModel.Goal(revision=args.revision), wait=args.wait,
                timeout=args.timeout, feedback=lambda f: print(progress_line(f), flush=True),
                hint="is the executor node running?")
        except ServiceUnavailable as err:
            print(f"pbd execute: {err}", file=sys.stderr)
            return EXIT_NO_EXECUTOR
    report = result.report
    end = ENDS.get(status, f"ended with status {status}")
    if report.execution_id:
        print(f"{report.execution_id} (model {report.model_revision}, scene {report.scene_id}): "
              f"{report.message}")
    else:
        print(f"pbd execute: {end}: {report.message}", file=sys.stderr)
    return EXIT_DONE if status == GoalStatus.STATUS_SUCCEEDED else EXIT_REFUSED
