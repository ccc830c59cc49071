"""
Show the current promising feature subset and its accuracies (from /pbd/model).

Reads the latched TaskModel (transient_local, so the latest model arrives at once)
and prints the subset, train and test accuracy, the number of demonstrations, whether
the learner converged, its strategy, the alternative subsets if any, the placements it
believes were mistakes (``robust``), and the question the learner waits on before the
robot acts, if one is open.
"""
from __future__ import annotations

import sys

from pbd_msgs.msg import TaskModel
from pbd_tools import graph
from pbd_tools.api import latest_message


def add_arguments(parser) -> None:
    parser.add_argument("--topic", default=graph.MODEL.path, help=f"default {graph.MODEL.path}")
    parser.add_argument("--wait", type=float, default=10.0, metavar="SECONDS",
                        help="how long to wait for a model (default 10)")
    parser.add_argument("--alternatives", type=int, default=10, metavar="N",
                        help="list at most N alternative subsets (default 10; 0 for all)")


def format_subset(model, max_alternatives: int = 0) -> str:
    """
    Return the human-readable summary of a pbd_msgs/msg/TaskModel that ``pbd subset`` prints.

    At most ``max_alternatives`` alternatives are listed (0: all), then how many more.
    """
    names, scores = list(model.subset), list(model.scores)
    if len(scores) == len(names):  # scores are optional: shown only when one per feature
        names = [f"{name} ({score:.3f})" for name, score in zip(names, scores)]
    subset = ", ".join(names) if names else "(empty)"
    test = (f"{model.test_accuracy:.3f} (previous model on the newest demonstration)"
            if model.has_test_accuracy else "n/a (first demonstration)")
    lines = [
        f"revision:        {model.revision}",
        f"strategy:        {model.strategy or '(unnamed)'}",
        f"subset:          {subset}",
        f"train accuracy:  {model.train_accuracy:.3f}",
        f"test accuracy:   {test}",
        f"demonstrations:  {model.demonstrations}",
        f"converged:       {'yes' if model.converged else 'no'}",
    ]
    if model.alternatives:
        shown = model.alternatives[:max_alternatives] if max_alternatives else model.alternatives
        n = len(model.alternatives)
        lines.append(f"alternatives:    {n} other subset{'s' if n > 1 else ''} of the same "
                     f"size fit{'' if n > 1 else 's'} every demonstration")
        lines += [f"  - {', '.join(alt.features) or '(empty)'}" for alt in shown]
        if len(shown) < len(model.alternatives):
            lines.append(f"  ... and {len(model.alternatives) - len(shown)} more "
                         "(--alternatives 0 lists all)")
    else:
        lines.append("alternatives:    none")
    if model.suspects:
        n = len(model.suspects)
        lines.append(f"suspects:        {n} placement{'s' if n > 1 else ''} believed to be "
                     f"{'mistakes' if n > 1 else 'a mistake'} (pbd demos lists them)")
        for s in model.suspects:
            towards = f", evidence says {s.suggested_place_id}" if s.suggested_place_id else ""
            lines.append(f"  - {s.demonstration_id}: {s.block_id} on {s.place_id}{towards} "
                         f"(confidence {s.confidence:.2f})")
    else:
        lines.append("suspects:        none")
    if model.open_question_id:
        lines.append(f"open question:   {model.open_question_id} (the robot acts after the "
                     f"answer: pbd answer)")
    return "\n".join(lines) + "\n"


def main(args) -> int:
    model = latest_message("subset", TaskModel, args.topic, args.wait)
    if model is None:
        print(f"pbd subset: no model on {args.topic} within {args.wait} s "
              f"(is the learner running, and has it seen a demonstration?)", file=sys.stderr)
        return 1
    sys.stdout.write(format_subset(model, args.alternatives))
    return 0
