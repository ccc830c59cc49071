"""
List the learner's demonstrations, show one, take one back or restore it.

    pbd demos                             every demonstration; * marks a suspected placement
    pbd demos show demo-scene-seed7       its placements: where each block went, flags
    pbd demos retract demo-scene-seed7    take the whole demonstration back
    pbd demos retract demo-scene-seed7 --block b0    only one placement of it
    pbd demos restore demo-scene-seed7 [--block b0]  undo a retraction

Reads the learner's latched /pbd/history; retract and restore call
/pbd/retract_demonstration. Nothing is deleted: a retraction is a stored record, the
model is relearnt without it, and restoring brings it back.
Retracting what is retracted already changes nothing and says so (exit 0, idempotent).
Exit status: 0 done, 1 refused (unknown id or block, restoring what was never
retracted), 2 no learner answering (or a missing ID, as argparse exits).
"""
from __future__ import annotations

import sys

from pbd_msgs.msg import DemonstrationHistory
from pbd_msgs.srv import RetractDemonstration
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once, latest_message, UsageError


def add_arguments(parser) -> None:
    parser.add_argument("verb", nargs="?", default="list",
                        choices=("list", "show", "retract", "restore"))
    parser.add_argument("demonstration_id", nargs="?", help="show, retract, restore: which")
    parser.add_argument("--block", default="", help="retract, restore: one placement only")
    add_wait_arguments(parser)


def format_history(history: DemonstrationHistory) -> str:
    """
    One line per demonstration, and what is retracted.

    A line: id, instructor, placements (block->place, * suspected, ! a mistake by the instructor's
    answer, ~ retracted).
    """
    if not history.demonstrations:
        return "no demonstrations yet\n"
    lines = []
    for d in history.demonstrations:
        moves = " ".join(f"{p.block_id}->{p.place_id or '?'}"
                         + ("*" if p.suspected else "") + ("!" if p.answer == "mistake" else "")
                         + ("~" if p.retracted else "")
                         for p in d.placements)
        state = " RETRACTED" if d.retracted else ""
        lines.append(f"{d.demonstration_id:32s} {d.instructor or '-':12s} {moves}{state}")
    if any(p.suspected for d in history.demonstrations for p in d.placements):
        lines.append("* suspected of being a mistake (pbd demos show ID)")
    if any(p.answer == "mistake" for d in history.demonstrations for p in d.placements):
        lines.append("! a mistake, the instructor said (left out; pbd demos show ID)")
    if any(p.retracted for d in history.demonstrations for p in d.placements):
        lines.append("~ retracted (pbd demos restore ID [--block B])")
    return "\n".join(lines) + "\n"


def format_demonstration(d) -> str:
    """Every placement of one demonstration with what the learner thinks of it."""
    lines = [f"demonstration {d.demonstration_id} (instructor {d.instructor or '-'}, scene "
             f"{d.scene_id or '-'})" + (": retracted" if d.retracted else "")]
    for p in d.placements:
        notes = []
        if p.suspected:
            notes.append(f"suspected: the rest of the evidence says "
                         f"{p.suggested_place_id or 'no place'} (confidence {p.confidence:.2f})")
        if p.retracted:
            notes.append("retracted")
        if p.answer:
            notes.append(f"instructor: {p.answer}")
        lines.append(f"  {p.block_id:4s} on {p.place_id or '?':4s} {'; '.join(notes)}".rstrip())
    return "\n".join(lines) + "\n"


def main(args) -> int:
    if args.verb != "list" and not args.demonstration_id:
        raise UsageError(f"pbd demos {args.verb} needs a demonstration id (pbd demos lists them)")
    if args.block and args.verb not in ("retract", "restore"):
        raise UsageError("--block goes with retract or restore")
    if args.verb in ("retract", "restore"):
        request = RetractDemonstration.Request(demonstration_id=args.demonstration_id,
                                               block_id=args.block,
                                               restore=args.verb == "restore")
        response = call_once("demos", RetractDemonstration, graph.RETRACT_DEMONSTRATION.path,
                             request, args, hint="is the learner node running?")
        if response is None:
            return 2
        print(response.message if response.accepted else f"refused: {response.message}")
        return 0 if response.accepted else 1
    history = latest_message("demos", DemonstrationHistory, graph.HISTORY.path, args.wait)
    if history is None:
        print(f"pbd demos: no history on {graph.HISTORY.path} within {args.wait} s "
              f"(is the learner running?)", file=sys.stderr)
        return 2
    if args.verb == "list":
        sys.stdout.write(format_history(history))
        return 0
    found = [d for d in history.demonstrations if d.demonstration_id == args.demonstration_id]
    if not found:
        known = ", ".join(d.demonstration_id for d in history.demonstrations) or "none"
        print(f"pbd demos show: unknown demonstration {args.demonstration_id!r} (known: "
              f"{known})", file=sys.stderr)
        return 1
    sys.stdout.write(format_demonstration(found[0]))
    return 0
