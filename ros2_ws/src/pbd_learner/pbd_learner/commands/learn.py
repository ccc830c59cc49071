"""
Learn offline from demonstrations in a JSONL file or a recorded bag, one JSON line each.

    pbd learn DEMOS.jsonl [--strategy S]      demonstrations, one JSON object per line
    pbd learn --bag BAG [--strategy S]        a teaching session recorded with pbd record

Each input line is one demonstration:

    {"features": [names...], "instances": [[values...], ...], "labels": [0|1, ...]}

(other keys, such as "scene_id", are ignored; blank lines are skipped). The optional
"scores" (object id -> {attribute: score in [0, 1]}: how sure a camera observer was of
each reading, :mod:`pbd_learner.reading_scores`) is checked, not learnt from. After each
one the learner prints

    {"demonstration": n, "subset": [...], "train_accuracy": x, "test_accuracy": x|null,
     "converged": bool, "steps": [...]}

plus, for a demonstration with scores, "reading_scores": {"objects": n, "least": x,
"least_sure": "OBJECT.ATTRIBUTE"} (the same from a bag's Demonstration.scores).

Malformed input -- bad JSON, a row of the wrong length, labels other than 0/1, feature
names changing between lines -- stops with "FILE:LINE: reason" on stderr and exit code 2;
the lines before it have been printed and nothing is learnt from the bad one.

With --bag the session recorded in a rosbag2 folder is relearnt, in the order it was
received: every demonstration on /pbd/demonstrations (corrections of executions
included; one delivered twice counts once), and what the learner's /pbd/history shows
changing between its snapshots: a demonstration or one placement retracted or
restored, an answer about a placement (mistake/intended). Answers about features are
on no topic, so they are not in a bag. Each change that gives a new model prints a line
as above with "event" (demonstration, retraction, restoration, answer) and "id" added.
A bag that cannot be read or holds no demonstration stops with exit code 2.

With --bag the strategy is, unless --strategy names one, the one the bag's models were
learnt with (the ``strategy`` of the newest TaskModel on /pbd/model), and
"pbd learn: strategy ..." on stderr says which and why; a bag without models is
relearnt with paper, the default.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, IO

from ..dataset import DatasetError
from ..demonstration_store import DemonstrationStore
from ..learning_session import LearningSession, RetractionError
from ..questions import PLACEMENT
from ..reading_scores import check_scores, summary
from ..refinement import IncrementalLearner
from ..strategies import available_strategies

EXIT_BAD_INPUT = 2
DEFAULT_STRATEGY = "paper"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("demos", metavar="DEMOS.jsonl", nargs="?",
                        help="demonstrations, one JSON object per line ('-' for stdin)")
    parser.add_argument("--bag", metavar="BAG",
                        help="relearn the teaching session recorded in this bag folder")
    parser.add_argument("--strategy", default=None,
                        help="refinement strategy: " + ", ".join(available_strategies())
                             + f" (default: {DEFAULT_STRATEGY}; with --bag the strategy of "
                               "the bag's models)")
    parser.add_argument("--model", action="store_true",
                        help="also print the final decision tree (as text) to stderr")


class InputError(ValueError):
    """A line that cannot be learnt from."""


def parse_record(text: str) -> dict[str, Any]:
    """Decode and shape-check one demonstration line (value checks are the learner's)."""
    try:
        record = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"bad JSON: {err.msg} at column {err.colno}") from None
    if not isinstance(record, dict):
        raise InputError("expected a JSON object with features, instances and labels")
    for key in ("features", "instances", "labels"):
        if key not in record:
            raise InputError(f"missing key {key!r}")
        if not isinstance(record[key], list):
            raise InputError(f"{key!r} must be a list")
    if not all(isinstance(f, str) for f in record["features"]):
        raise InputError("feature names must be strings")
    for i, row in enumerate(record["instances"]):
        if not isinstance(row, list):
            raise InputError(f"instance {i} is not a list")
        if any(isinstance(v, (list, dict)) for v in row):
            raise InputError(f"instance {i} has a value that is a list or object")
    for i, v in enumerate(record["labels"]):
        # JSON true/false would pass as 1/0 in Python; the format says 0 or 1.
        if isinstance(v, bool) or not isinstance(v, int) or v not in (0, 1):
            raise InputError(f"label {i} is {json.dumps(v)}; labels must be 0 or 1")
    return record


def record_scores(record: dict[str, Any]) -> dict | None:
    """Return the checked "scores" of a record (None without), DatasetError for bad ones."""
    if "scores" not in record:
        return None
    objects = None
    if isinstance(record.get("blocks"), list) and isinstance(record.get("places"), list):
        objects = {str(o) for o in record["blocks"] + record["places"]}
    return check_scores(record["scores"], objects)


def with_scores(line: dict, scores: dict | None) -> dict:
    """Return an output line with "reading_scores" added for a demonstration that has them."""
    told = summary(scores) if scores else None
    return {**line, "reading_scores": told} if told else line


def run(stream: IO[str], name: str, strategy: str, out: IO[str], err: IO[str],
        show_model: bool = False) -> int:
    try:
        learner = IncrementalLearner(strategy)
    except ValueError as e:
        print(f"pbd learn: {e}", file=err)
        return EXIT_BAD_INPUT
    for lineno, text in enumerate(stream, start=1):
        if not text.strip():
            continue
        try:
            record = parse_record(text)
            scores = record_scores(record)
            update = learner.add_record(record)
        except (InputError, DatasetError) as e:
            print(f"{name}:{lineno}: {e}", file=err)
            return EXIT_BAD_INPUT
        out.write(json.dumps(with_scores(update.to_dict(), scores)) + "\n")
        out.flush()
    if learner.last is None:
        print(f"{name}: no demonstrations", file=err)
        return EXIT_BAD_INPUT
    if show_model:
        print(learner.model.to_text(), file=err)
    return 0


def history_changes(before, after):
    """
    Find what changed between two of the learner's history snapshots, in order.

    ``before`` and ``after`` are DemonstrationHistory messages (``before`` None for the
    first). Yields ("retract" | "restore", demonstration id, block id or "") and ("answer",
    demonstration id, block id, answer). A demonstration new in ``after`` is no change
    (it comes on the demonstrations topic); placements of a demonstration retracted
    whole, before or after, follow the whole one and are no change of their own.
    """
    old = {d.demonstration_id: d for d in (before.demonstrations if before else ())}
    for d in after.demonstrations:
        was = old.get(d.demonstration_id)
        if was is None:
            continue
        if d.retracted != was.retracted:
            yield ("retract" if d.retracted else "restore", d.demonstration_id, "")
        placed = {p.block_id: p for p in was.placements}
        for p in d.placements:
            q = placed.get(p.block_id)
            if q is None:
                continue
            if p.retracted != q.retracted and not (d.retracted or was.retracted):
                yield ("retract" if p.retracted else "restore", d.demonstration_id, p.block_id)
            if p.answer != q.answer and p.answer:
                yield ("answer", d.demonstration_id, p.block_id, p.answer)


def relearn_bag(bag: str, strategy: str, warn, scores: dict | None = None):
    """
    Replay the teaching session recorded in ``bag`` into a fresh session in memory.

    Yields (event, id, update, session) for every demonstration, retraction,
    restoration or answer that gave a new model (see the module docstring). BagError
    for a bag that cannot be read, ValueError for an unknown strategy; ``warn(text)``
    is told about a recorded message that cannot be learnt from (it is left out).
    ``scores``, when given, gets demonstration id -> its checked reading scores (those
    that have them; bad ones are told to ``warn`` and left out, the demonstration kept).
    """
    # Imported here, not at the top: learning from a JSONL file needs no ROS at all.
    from pbd_msgs.msg import Demonstration, DemonstrationHistory
    from pbd_tools import graph
    from pbd_tools.bag import BagError, check_installed_type, open_bag
    from pbd_tools.interfaces import InterfaceError
    from rclpy.serialization import deserialize_message

    from ..nodes.conversions import (demonstration_arrays, demonstration_placements,
                                     demonstration_scores)

    session = LearningSession(DemonstrationStore(":memory:"), strategy)
    reader = open_bag(bag)
    try:
        wanted = [c for c in reader.connections
                  if c.topic in (graph.DEMONSTRATIONS.path, graph.HISTORY.path)]
        for c in wanted:
            try:
                check_installed_type(c)
            except InterfaceError as err:
                raise BagError(f"{bag}: cannot read {c.topic}: {err}") from None
        history = None
        for connection, _, raw in reader.messages(connections=wanted):
            if connection.topic == graph.DEMONSTRATIONS.path:
                msg = deserialize_message(bytes(raw), Demonstration)
                names, rows, labels = demonstration_arrays(msg)
                blocks, places = demonstration_placements(msg)
                try:
                    update = session.add_demonstration(
                        msg.demonstration_id, names, rows, labels, blocks=blocks,
                        places=places, instructor=msg.instructor, scene_id=msg.scene_id)
                except DatasetError as err:
                    warn(f"demonstration {msg.demonstration_id or '(no id)'} left out: {err}")
                    continue
                if scores is not None and msg.scores:
                    named = (blocks or []) + (places or [])
                    try:
                        scores[msg.demonstration_id] = check_scores(demonstration_scores(msg),
                                                                    named or None)
                    except DatasetError as err:
                        warn(f"the reading scores of {msg.demonstration_id} left out: {err}")
                if update is not None:
                    yield "demonstration", msg.demonstration_id, update, session
                continue
            snapshot = deserialize_message(bytes(raw), DemonstrationHistory)
            for change in history_changes(history, snapshot):
                update = _apply(session, change, warn)
                if update is not None:
                    yield (("retraction", "restoration", "answer")[
                        ("retract", "restore", "answer").index(change[0])],
                        "/".join(x for x in change[1:3] if x), update, session)
            history = snapshot
    finally:
        reader.close()


def _apply(session: LearningSession, change: tuple, warn):
    """Apply one history change to ``session``; return its update (None: no change)."""
    if change[0] == "answer":
        _, demonstration_id, block_id, answer = change
        session.store.add_answer(f"bag-answer-{len(session.store.answers()) + 1}",
                                 PLACEMENT, answer, demonstration_id=demonstration_id,
                                 block_id=block_id)
        session.rebuild(session.strategy)
        return session.update
    kind, demonstration_id, block_id = change
    try:
        changed, _ = session.retract(demonstration_id, block_id, restore=kind == "restore")
    except RetractionError as err:
        warn(f"a recorded {kind} left out: {err}")
        return None
    return session.update if changed else None


def recorded_strategies(bag: str) -> list[str]:
    """
    List the strategies the bag's models (TaskModel on /pbd/model) name, in recorded order.

    Each once, the newest last. BagError for a bag that cannot be read.
    """
    from pbd_msgs.msg import TaskModel
    from pbd_tools import graph
    from pbd_tools.bag import check_installed_type, open_bag
    from pbd_tools.interfaces import InterfaceError
    from rclpy.serialization import deserialize_message

    found: list[str] = []
    reader = open_bag(bag)
    try:
        models = [c for c in reader.connections if c.topic == graph.MODEL.path]
        try:
            for c in models:
                check_installed_type(c)
        except InterfaceError:
            return []   # models of another definition name no strategy we can trust
        for _, _, raw in reader.messages(connections=models):
            strategy = deserialize_message(bytes(raw), TaskModel).strategy[:100]
            if strategy:
                if strategy in found:
                    found.remove(strategy)
                found.append(strategy)
    finally:
        reader.close()
    return found


def bag_strategy(bag: str, err: IO[str]) -> str:
    """Choose the strategy to relearn ``bag`` with (its models'), saying which on ``err``."""
    found = recorded_strategies(bag)
    if not found:
        print(f"pbd learn: strategy {DEFAULT_STRATEGY} (the default: the bag holds no "
              f"models naming theirs)", file=err)
        return DEFAULT_STRATEGY
    earlier = f"; earlier models: {', '.join(found[:-1])}" if len(found) > 1 else ""
    print(f"pbd learn: strategy {found[-1]} (the strategy of the bag's models{earlier})",
          file=err)
    return found[-1]


def run_bag(bag: str, strategy: str | None, out: IO[str], err: IO[str],
            show_model: bool = False) -> int:
    """
    Relearn the session recorded in ``bag`` with ``strategy``, one line per model.

    ``strategy`` None: the one the bag's models were learnt with (:func:`bag_strategy`).
    """
    try:
        if strategy is None:
            strategy = bag_strategy(bag, err)
        learner = None
        scores: dict[str, dict] = {}     # demonstration id -> its reading scores
        for event, subject, update, session in relearn_bag(
                bag, strategy, warn=lambda text: print(f"pbd learn: {text}", file=err),
                scores=scores):
            line = {"event": event, "id": subject, **update.to_dict()}
            out.write(json.dumps(with_scores(line, scores.get(subject))) + "\n")
            out.flush()
            learner = session.learner
    except ValueError as e:   # a BagError, or an unknown strategy
        print(f"pbd learn: {e}", file=err)
        return EXIT_BAD_INPUT
    if learner is None:
        print(f"pbd learn: {bag}: no demonstrations", file=err)
        return EXIT_BAD_INPUT
    if show_model:
        print(learner.model.to_text(), file=err)
    return 0


def main(args: argparse.Namespace) -> int:
    try:
        return _main(args)
    except BrokenPipeError:   # e.g. piped into `head`: stop quietly
        sys.stdout = open(os.devnull, "w")
        return 0


def _main(args: argparse.Namespace) -> int:
    if (args.demos is None) == (args.bag is None):
        print("pbd learn: give either DEMOS.jsonl or --bag BAG", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.bag is not None:
        return run_bag(args.bag, args.strategy, sys.stdout, sys.stderr, args.model)
    strategy = args.strategy or DEFAULT_STRATEGY
    if args.demos == "-":
        return run(sys.stdin, "<stdin>", strategy, sys.stdout, sys.stderr, args.model)
    try:
        stream = open(args.demos, encoding="utf-8")
    except OSError as e:
        print(f"pbd learn: cannot read {args.demos}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with stream:
        return run(stream, args.demos, strategy, sys.stdout, sys.stderr, args.model)


if __name__ == "__main__":  # python -m pbd_learner.commands.learn DEMOS.jsonl
    _parser = argparse.ArgumentParser(prog="pbd learn", description=__doc__,
                                      formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
