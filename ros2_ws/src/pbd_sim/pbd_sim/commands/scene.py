"""
Load a new scene into the world (the first step of demonstrating by hand).

Samples the scene from --seed (or loads --file, a JSON scene as written by
``Scene.to_dict``, for example the robot's proposal) and prints its blocks and places.
Then put blocks on places with ``pbd place`` and press ``pbd finish``.
Exit status: 0 loaded, 1 refused, 2 no world node.
"""
from __future__ import annotations

import json
import sys

from pbd_msgs.srv import ResetScene
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once

from ..matching_task import ATTRIBUTES, Scene
from ..nodes.scene_msgs import scene_from_msg, scene_to_msg


def add_arguments(parser) -> None:
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--seed", type=int, help="sample the scene from this seed")
    source.add_argument("--file", help="load this JSON scene")
    add_wait_arguments(parser, timeout=30.0)


def scene_text(scene) -> str:
    """Return a pbd_sim Scene as a table: one line per object, its Table I attributes."""
    shown = [a for a in ATTRIBUTES if not a.startswith("f")]
    lines = [f"scene {scene.scene_id}"]
    for label, objects in (("blocks", scene.blocks), ("places", scene.places)):
        lines.append(f"  {label}:")
        for o in objects:
            main = "  ".join(f"{a}={o.attributes[a]}" for a in shown)
            noise = "".join(o.attributes[a] for a in ATTRIBUTES if a.startswith("f"))
            lines.append(f"    {o.id:4s} {main}  f1..f10={noise}")
    return "\n".join(lines)


def main(args) -> int:
    request = ResetScene.Request()
    if args.file is not None:
        try:
            with open(args.file, encoding="utf-8") as f:
                request.scene = scene_to_msg(Scene.from_dict(json.load(f)))
        except (OSError, ValueError, KeyError, TypeError) as err:
            print(f"pbd scene: cannot read a scene from {args.file}: {err}", file=sys.stderr)
            return 2
        request.use_given_scene = True
    else:
        if args.seed < 0:
            print("pbd scene: --seed must be >= 0", file=sys.stderr)
            return 2
        request.seed = args.seed
    response = call_once("scene", ResetScene, graph.WORLD_RESET.path, request, args,
                         "is the world node running?")
    if response is None:
        return 2
    if not response.success:
        print(f"refused: {response.message}")
        return 1
    print(scene_text(scene_from_msg(response.scene)))
    return 0
