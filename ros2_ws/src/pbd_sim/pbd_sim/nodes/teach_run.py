"""
``ros2 run pbd_sim teach``: one scripted teaching run that exits with its outcome.

Starts the teaching graph of pbd_sim's ``teach.launch.yaml`` (world, observer, learner,
proposer, executor and the scripted instructor) with the same ``name:=value`` arguments
and returns the instructor's exit status: 0 when the robot learned the task, 1 when it
did not within ``max_demonstrations``, 3 when the graph got stuck (see
``pbd_sim.nodes.instructor_node``); 130 after Ctrl-C.

    ros2 run pbd_sim teach strategy:=robust mistakes:=1
    ros2 run pbd_sim teach --show-args

Each run is a fresh teaching session, stored in ``~/.ros/pbd/sessions/<id>/``
(``pbd sessions`` lists them); ``session:=ID`` resumes one with its demonstrations.

Why it exists: ``ros2 launch`` does not pass a process's exit code on (it returns 0 after
``on_exit: shutdown``), so a script, CI job or ``docker run`` on a full ROS 2 install cannot
tell a failed teaching run from a good one. This runs the file with the project's own
launch runner instead: it is ``pbd launch pbd_sim teach.launch.yaml ARGS``
(:mod:`pbd_tools.launch_file` and :mod:`pbd_tools.process_group`), which returns the
status of the ``on_exit: shutdown`` node, the instructor.
The name follows the launch file it runs; it is not ``pbd teach``, which opens the
browser console for teaching by hand and has no scripted instructor.
"""
from __future__ import annotations

import argparse
import sys

from pbd_tools import cli

PACKAGE = "pbd_sim"
LAUNCH_FILE = "teach.launch.yaml"


def parser() -> argparse.ArgumentParser:
    """Build the command line: launch arguments, and launch's listing and dry-run flags."""
    out = argparse.ArgumentParser(
        prog="ros2 run pbd_sim teach",
        description=(f"Run {PACKAGE}'s {LAUNCH_FILE} (a scripted teaching run) and exit "
                     f"with the instructor's status: 0 when the robot learned the task."),
        epilog="Example: ros2 run pbd_sim teach strategy:=robust mistakes:=1")
    out.add_argument("arguments", nargs="*", metavar="name:=value",
                     help=f"launch arguments of {LAUNCH_FILE} (list them with --show-args)")
    out.add_argument("-s", "--show-args", action="store_true",
                     help="print the launch arguments and exit")
    out.add_argument("--dry-run", action="store_true",
                     help="print the command of every process and exit")
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the teaching graph to its end and return the instructor's exit status."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    flags = ["--show-args"] * args.show_args + ["--dry-run"] * args.dry_run
    return cli.main(["launch", *flags, PACKAGE, LAUNCH_FILE, *args.arguments])


if __name__ == "__main__":
    sys.exit(main())
