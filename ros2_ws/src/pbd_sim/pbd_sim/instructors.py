"""
The scripted instructors of the matching task: which scene each demonstration shows.

The paper's Section III compares two: a *random* instructor, who demonstrates whatever
scene the simulator generates, and a *deliberate* one, who chooses scenes that show the
task well. Both draw every random choice from the ``numpy.random.Generator`` they are
given, so the same seed gives the same scenes. What the instructor then does with a
scene (put every block on its matching place) is :func:`pbd_sim.matching_task.demonstrate`.
"""
from __future__ import annotations

import numpy as np

from pbd_learner.information import conditional_mutual_information_table

from .matching_task import (ATTRIBUTES, build_scene, check_sizes, coded_instances, demonstrate,
                            draw_seed, FEATURE_NAMES, MatchingRule, rule_types, sample_scene,
                            Scene)


class RandomInstructor:
    """Shows scenes generated at random by the simulator (the paper's "random generation")."""

    def __init__(self, rule: MatchingRule, rng: np.random.Generator, *, n_blocks: int = 5,
                 n_places: int = 4):
        check_sizes(rule, n_blocks, n_places)
        self.rule, self.rng = rule, rng
        self.n_blocks, self.n_places = n_blocks, n_places
        self.count = 0

    def next_scene(self) -> Scene:
        scene = sample_scene(self.rule, self.rng, n_blocks=self.n_blocks,
                             n_places=self.n_places, scene_id=f"random-{self.count:03d}")
        self.count += 1
        return scene


class DeliberateInstructor:
    """
    A careful instructor (Section III): full coverage of the goal state, uninformative noise.

    Each scene is built in two steps.

    1. *Coverage.* Place types are all distinct (all 4 for the paper's domain); block types
       are chosen greedily, each slot taking the type least used so far in this scene, then
       least used over all earlier scenes (ties at random). With 5 blocks and 4 types every
       scene contains every block type, so it covers all 16 (block type, place type)
       goal-state instances, and the fifth block rotates through the types so that, over
       the demonstrations, each place type receives equally many positives.
    2. *Noise.* ``n_candidates`` assignments of all attributes outside the rule are drawn,
       each balanced within the scene (every noise attribute splits the blocks 3/2 and the
       places 2/2). For each candidate the instances of all scenes so far plus this one are
       scored by how much any noise feature ``N`` tells about the label, alone or given
       any other feature ``Z`` (what a greedy mutual-information learner looks at):

           s(N) = max( I(N; Y), max_Z I(N; Y | Z) ),
           score = ( max_N s(N), mean_N s(N) )   (compared lexicographically),

       and the candidate with the lowest score is shown.
    """

    def __init__(self, rule: MatchingRule, rng: np.random.Generator, *, n_blocks: int = 5,
                 n_places: int = 4, n_candidates: int = 32):
        check_sizes(rule, n_blocks, n_places)
        if n_candidates < 1:
            raise ValueError(f"n_candidates must be at least 1, got {n_candidates}")
        self.rule, self.rng = rule, rng
        self.n_blocks, self.n_places, self.n_candidates = n_blocks, n_places, n_candidates
        self.count = 0
        self._block_uses = {t: 0 for t in rule_types(rule)}
        self._place_uses = {t: 0 for t in rule_types(rule)}
        self._X = np.zeros((0, len(FEATURE_NAMES)), dtype=np.int64)
        self._y = np.zeros(0, dtype=np.int64)
        relevant = set(rule.relevant_features)
        self._noise_cols = np.array([j for j, f in enumerate(FEATURE_NAMES)
                                     if f not in relevant])

    @staticmethod
    def _least_used(g, uses_total, uses_here, allowed):
        key = [(uses_here.get(t, 0), uses_total[t], g.random()) for t in allowed]
        return allowed[min(range(len(allowed)), key=key.__getitem__)]

    def _balanced(self, g, n_objects, attributes):
        """Per attribute, a shuffled column with ``n // 2`` of one value (which one at random)."""
        cols = {}
        for a in attributes:
            col = np.array([0] * (n_objects // 2) + [1] * (n_objects - n_objects // 2))
            if g.random() < 0.5:
                col = 1 - col
            cols[a] = g.permutation(col)
        return [{a: int(cols[a][i]) for a in attributes} for i in range(n_objects)]

    def next_scene(self) -> Scene:
        seed = draw_seed(self.rng)
        g = np.random.default_rng(seed)
        rule = self.rule
        # 1. coverage
        place_types: list = []
        for _ in range(self.n_places):
            free = [t for t in rule_types(rule) if t not in place_types]
            place_types.append(self._least_used(g, self._place_uses, {}, free))
        place_types = [place_types[i] for i in g.permutation(self.n_places)]
        block_types: list = []
        here: dict = {}
        for _ in range(self.n_blocks):
            t = self._least_used(g, self._block_uses, here, place_types)
            here[t] = here.get(t, 0) + 1
            block_types.append(t)
        block_types = [block_types[i] for i in g.permutation(self.n_blocks)]
        # 2. noise
        block_noise_attrs = [a for a in ATTRIBUTES if a not in rule.object_attributes]
        place_noise_attrs = [a for a in ATTRIBUTES if a not in rule.place_attributes]
        best = None
        for _ in range(self.n_candidates):
            scene = build_scene(rule, f"deliberate-{self.count:03d}", seed, block_types,
                                place_types,
                                self._balanced(g, self.n_blocks, block_noise_attrs),
                                self._balanced(g, self.n_places, place_noise_attrs))
            X, y = coded_instances(scene, demonstrate(scene, rule))
            X_all = np.concatenate([self._X, X])
            y_all = np.concatenate([self._y, y])
            s = conditional_mutual_information_table(X_all, y_all, self._noise_cols).max(axis=1)
            score = (float(s.max()), float(s.mean()))
            if best is None or score < best[0]:
                best = (score, scene, X, y)
        _, scene, X, y = best
        self._X = np.concatenate([self._X, X])
        self._y = np.concatenate([self._y, y])
        for t in block_types:
            self._block_uses[t] += 1
        for t in place_types:
            self._place_uses[t] += 1
        self.count += 1
        return scene
