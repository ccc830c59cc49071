"""
Render a scene before and after the instructor's demonstration to PNG files.

Builds the scene a random or deliberate instructor would show for a task (seeded), renders
it top-down and angled, lets the instructor demonstrate (by hand, or with the arm with
--use-arm) and renders again. Writes <out>/scene_before_top.png, scene_before_angled.png,
scene_after_top.png and scene_after_angled.png, and prints the scene and the placements.

Example (the README pictures):  ./pbd render --seed 1 --out docs/images
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .. import matching_task as mt
from ..demonstration import perform_demonstration
from ..instructors import DeliberateInstructor, RandomInstructor
from ..render import write_png
from ..world import TabletopWorld


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=1, help="seed of the instructor (default 1)")
    parser.add_argument("--task", default="task1", help="task name (task1..task5, default task1)")
    parser.add_argument("--instructor", choices=("random", "deliberate"), default="deliberate",
                        help="which instructor chooses the scene (default deliberate)")
    parser.add_argument("--out", default="docs/images", help="output folder (default docs/images)")
    parser.add_argument("--use-arm", action="store_true",
                        help="the instructor demonstrates with the arm instead of by hand")
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--height", type=int, default=768)


def main(args) -> int:
    if args.task not in mt.TASKS:
        print(f"pbd render: unknown task {args.task!r}; choose one of {sorted(mt.TASKS)}")
        return 2
    if args.width < 16 or args.height < 16:
        print("pbd render: --width and --height must be at least 16 pixels")
        return 2
    rule = mt.TASKS[args.task]
    cls = DeliberateInstructor if args.instructor == "deliberate" else RandomInstructor
    scene = cls(rule, np.random.default_rng(args.seed)).next_scene()
    out = Path(args.out)
    print(f"scene {scene.scene_id} (seed {scene.seed}), rule {rule.name}: {rule.pairs}")
    for o in scene.blocks + scene.places:
        print(f"  {o.id}: " + ", ".join(f"{a}={o.attributes[a]}" for a in mt.ATTRIBUTES[:5]))
    with TabletopWorld() as world:
        world.load_scene(scene)
        written = []
        for view in ("top", "angled"):
            written.append(write_png(world.render(view, args.width, args.height),
                                     out / f"scene_before_{view}.png"))
        failed = 0
        for r in perform_demonstration(world, rule, use_arm=args.use_arm):
            print(("  ok    " if r.success else "  FAIL  ") + r.message)
            failed += not r.success
        for view in ("top", "angled"):
            written.append(write_png(world.render(view, args.width, args.height),
                                     out / f"scene_after_{view}.png"))
    for path in written:
        print(f"wrote {path}")
    return 1 if failed else 0
