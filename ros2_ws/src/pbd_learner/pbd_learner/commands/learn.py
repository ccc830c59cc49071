"""
Learn offline from demonstrations in a JSONL file, printing one JSON line per demonstration.

Each input line is one demonstration:

    {"features": [names...], "instances": [[values...], ...], "labels": [0|1, ...]}

(other keys, such as "scene_id", are ignored; blank lines are skipped). After each one the
learner prints

    {"demonstration": n, "subset": [...], "train_accuracy": x, "test_accuracy": x|null,
     "converged": bool, "steps": [...]}

Malformed input -- bad JSON, a row of the wrong length, labels other than 0/1, feature
names changing between lines -- stops with "FILE:LINE: reason" on stderr and exit code 2;
the lines before it have been printed and nothing is learnt from the bad one.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, IO

from ..dataset import DatasetError
from ..refinement import IncrementalLearner
from ..strategies import available_strategies

EXIT_BAD_INPUT = 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("demos", metavar="DEMOS.jsonl",
                        help="demonstrations, one JSON object per line ('-' for stdin)")
    parser.add_argument("--strategy", default="paper",
                        help="refinement strategy: " + ", ".join(available_strategies())
                             + " (default: paper)")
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
            update = learner.add_record(record)
        except (InputError, DatasetError) as e:
            print(f"{name}:{lineno}: {e}", file=err)
            return EXIT_BAD_INPUT
        out.write(json.dumps(update.to_dict()) + "\n")
        out.flush()
    if learner.last is None:
        print(f"{name}: no demonstrations", file=err)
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
    if args.demos == "-":
        return run(sys.stdin, "<stdin>", args.strategy, sys.stdout, sys.stderr, args.model)
    try:
        stream = open(args.demos, encoding="utf-8")
    except OSError as e:
        print(f"pbd learn: cannot read {args.demos}: {e.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with stream:
        return run(stream, args.demos, args.strategy, sys.stdout, sys.stderr, args.model)


if __name__ == "__main__":  # python -m pbd_learner.commands.learn DEMOS.jsonl
    _parser = argparse.ArgumentParser(prog="pbd learn", description=__doc__,
                                      formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
