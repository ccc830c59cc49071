r"""
Benchmark (not a test): the cost of one placement by hand as the world's body pool grows.

The world reuses its bodies across scene loads (:class:`pbd_sim.bodies.BodyPool`: memory
stays flat over 1,000 loads, results/robustness/soak.md); a parked body is still part of
the physics. This loads ``--scenes`` scenes of task1 (random instructor) in one
``TabletopWorld``, in turn, and times every placement by hand (``use_arm=False``: the
block is set on its place and the physics settles it), printing per scene the number of
bodies and the median placement.

    PYTHONPATH=ros2_ws/src/pbd_learner:ros2_ws/src/pbd_sim \
        python benchmarks/bench_world_placements.py --scenes 40
"""
from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)

    from pbd_sim.instructors import RandomInstructor
    from pbd_sim.matching_task import demonstrate, PAPER_TASK
    from pbd_sim.world import TabletopWorld

    instructor = RandomInstructor(PAPER_TASK, np.random.default_rng(args.seed))
    print("| scene | bodies | median placement (ms) |")
    print("|---:|---:|---:|")
    with TabletopWorld() as world:
        for k in range(args.scenes):
            scene = dataclasses.replace(instructor.next_scene(), scene_id=f"bench-{k}")
            world.load_scene(scene)
            times = []
            for block_id, place_id in demonstrate(scene, PAPER_TASK).items():
                t = time.perf_counter()
                world.place_block(block_id, place_id, "instructor", use_arm=False)
                times.append(1e3 * (time.perf_counter() - t))
            print(f"| {k + 1} | {world.bc.getNumBodies()} | {statistics.median(times):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
