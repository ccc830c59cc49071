"""The suites count a subset as certain only when its update enumerated every alternative."""
from __future__ import annotations

import numpy as np

from pbd_learner.refinement import IncrementalLearner
from pbd_learner.strategies.robust import RobustStrategy
from pbd_sim import matching_task as mt
from pbd_sim.experiments.recovery import enumeration_complete
from pbd_sim.instructors import RandomInstructor


def _updates(**params):
    rule = mt.TASKS["task1"]
    instructor = RandomInstructor(rule, np.random.default_rng(7))
    learner = IncrementalLearner(RobustStrategy(**params))
    out = []
    for k in range(3):
        rec = mt.demonstration_record(instructor.next_scene(), rule)
        out.append(learner.add_demonstration(rec["features"], rec["instances"], rec["labels"],
                                             demonstration_id=f"d{k}", blocks=rec["blocks"],
                                             places=rec["places"]))
    return out


def test_an_update_stopped_at_its_deadline_did_not_enumerate_everything():
    assert all(u.certain for u in _updates(deadline=None))
    ticks = iter(range(0, 10_000_000, 1000))     # every look at the clock: 1000 s later
    stopped = [u for u in _updates(deadline=0.2, clock=lambda: next(ticks)) if not u.certain]
    assert stopped
    # Their steps name no capped enumeration: the steps alone would call them complete.
    assert not any("capped" in s.reason for u in stopped for s in u.steps)
    assert not any(enumeration_complete(u) for u in stopped)
