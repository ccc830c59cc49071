"""What the demonstrating commands (scene, place, finish) share: the call and the printout."""
from __future__ import annotations

import sys


def scene_text(scene) -> str:
    """A pbd_sim Scene as a table: one line per object, its Table I attributes."""
    from pbd_sim.matching_task import ATTRIBUTES

    shown = [a for a in ATTRIBUTES if not a.startswith("f")]
    lines = [f"scene {scene.scene_id}"]
    for label, objects in (("blocks", scene.blocks), ("places", scene.places)):
        lines.append(f"  {label}:")
        for o in objects:
            main = "  ".join(f"{a}={o.attributes[a]}" for a in shown)
            noise = "".join(o.attributes[a] for a in ATTRIBUTES if a.startswith("f"))
            lines.append(f"    {o.id:4s} {main}  f1..f10={noise}")
    return "\n".join(lines)


def run_call(prog: str, srv_type, service: str, request, args, hint: str):
    """Call the service from a hidden node; None (after printing why) when it is missing."""
    from pbd_learner.graph_tools.cli_node import cli_node
    from pbd_learner.graph_tools.service_call import ServiceUnavailable, call_service

    with cli_node(prog) as node:
        try:
            return call_service(node, srv_type, service, request, wait=args.wait,
                                timeout=args.timeout, hint=hint)
        except ServiceUnavailable as err:
            print(f"pbd {prog}: {err}", file=sys.stderr)
            return None
