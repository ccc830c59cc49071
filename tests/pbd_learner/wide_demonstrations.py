"""
The matching task widened with noise features: d features instead of the task's 30.

Shared by benchmarks/bench_scaling.py (time per update as features grow) and
test_exact_fast_paths.py (the fast paths answer as the reference on such data). To reach
d features every block and every place also gets (d - 30) / 2 extra random binary
attributes, ``object.xK`` / ``place.xK``, noise of the same kind as f1..f10.
"""
from __future__ import annotations

import numpy as np

from pbd_sim import matching_task as mt
from pbd_sim.errors import PlacementErrors


def noisy_demonstrations(d: int, n_demos: int, seed: int, rule=mt.PAPER_TASK, *,
                         mistakes: int = 0, mistake_rate: float = 0.0):
    """
    ``n_demos`` demonstrations of ``rule`` over ``d >= 30`` features (see module doc).

    Each is ``(names, rows, labels, blocks, places)``, with ``mistakes`` wrong placements
    among the first 12, and each placement wrong with probability ``mistake_rate``
    (:class:`pbd_sim.errors.PlacementErrors`).
    """
    if d < len(mt.FEATURE_NAMES):
        raise ValueError(f"d must be at least {len(mt.FEATURE_NAMES)}")
    rng = np.random.default_rng(seed)
    extra = d - len(mt.FEATURE_NAMES)
    n_obj = extra // 2
    names = (list(mt.FEATURE_NAMES) + [f"object.x{i}" for i in range(n_obj)]
             + [f"place.x{i}" for i in range(extra - n_obj)])
    errors = PlacementErrors(np.random.default_rng([seed, 1]), mistakes=mistakes,
                             rate=mistake_rate, within=min(12, n_demos))
    demos = []
    for i in range(n_demos):
        scene = mt.sample_scene(rule, rng)
        rec = mt.demonstration_record(scene, rule,
                                      errors.apply(scene, mt.demonstrate(scene, rule), i))
        n_places = len(scene.places)
        block_noise = rng.integers(0, 2, (len(scene.blocks), n_obj)).astype(str)
        place_noise = rng.integers(0, 2, (n_places, extra - n_obj)).astype(str)
        rows = [list(r) + block_noise[i // n_places].tolist() + place_noise[i % n_places].tolist()
                for i, r in enumerate(rec["instances"])]
        demos.append((names, rows, rec["labels"], rec["blocks"], rec["places"]))
    return demos
