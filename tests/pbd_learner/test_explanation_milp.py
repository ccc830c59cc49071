"""
The integer program for ``robust``'s objective against the reference search; the deadline.

The brute-force checks of both solvers are in test_explanations.py; here the problems are of
the matching task's size (too big for brute force) and the reference is the search by
levels. The deadline (of both solvers) is a budget of steps (:class:`SolveBudget`: search
nodes, or solves of the program), or an injected clock, so nothing depends on timing.
"""
import numpy as np
import pytest

from explanations_reference import valid_ref
from pbd_learner.explanations import Explanation, ExplanationSearch, NoExplanation, Prices
from pbd_learner.focus import FocusSolver
from pbd_learner.min_features import IncrementalMinFeatures, NoConsistentSubset
from pbd_learner.refinement import IncrementalLearner
from pbd_learner.search_budget import Budget, SolveBudget
from pbd_learner.strategies import RobustStrategy

ROBUST = Prices.from_rates(0.005, 0.05)       # the robust strategy's defaults


def matching(seed, demos=10, blocks=4, places=4, d_obj=5, d_place=5, rate=0.08):
    """
    Scenes of the matching task's shape, some placements wrong.

    Block attributes then place attributes (binary); the block goes to the first place whose
    attributes 0 and 1 equal its own (a random one when none does), or with probability
    ``rate`` to another. Returns (X, y, unit, demo, groups, wrong units).
    """
    rng = np.random.default_rng(seed)
    rows, labels, units, demo_of, wrong = [], [], [], [], []
    u = 0
    for k in range(demos):
        P = rng.integers(0, 2, (places, d_place))
        while len(np.unique(P, axis=0)) < places:       # a scene's places differ
            P = rng.integers(0, 2, (places, d_place))
        for _ in range(blocks):
            b = rng.integers(0, 2, d_obj)
            fits = [i for i in range(places) if np.array_equal(b[:2], P[i, :2])]
            target = fits[0] if fits else int(rng.integers(places))
            if rng.random() < rate:
                target = int((target + rng.integers(1, places)) % places)
                wrong.append(u)
            for i in range(places):
                rows.append(np.concatenate([b, P[i]]))
                labels.append(int(i == target))
                units.append(u)
                demo_of.append(k)
            u += 1
    return (np.array(rows), np.array(labels), np.array(units), np.array(demo_of),
            [0] * d_obj + [1] * d_place, wrong)


def updates(X, y, unit, demo):
    """Yield the data after each demonstration."""
    for k in range(int(demo.max()) + 1):
        part = demo <= k
        yield X[part], y[part], unit[part], demo[part]


@pytest.mark.parametrize("seed", range(12))
def test_the_program_finds_the_references_optimum_and_ties_on_every_update(seed):
    X, y, unit, demo, groups, _ = matching(seed)
    ref = ExplanationSearch(groups, ROBUST, solver="levels")
    prog = ExplanationSearch(groups, ROBUST, solver="milp")
    compared = 0
    for args in updates(X, y, unit, demo):
        want, got = ref.update(*args), prog.update(*args)
        assert got.cost == pytest.approx(want.cost, abs=1e-9)
        assert got.certain and got.lower_bound == got.cost
        if want.complete:
            assert got.complete and got.explanations == want.explanations
            compared += 1
    assert compared >= 8


@pytest.mark.parametrize("seed", range(4))
def test_the_same_with_answers_kept_and_left_out_placements(seed):
    X, y, unit, demo, groups, wrong = matching(100 + seed, demos=8, rate=0.15)
    rng = np.random.default_rng(seed)
    units = np.unique(unit)
    kept = frozenset(int(u) for u in units if u not in wrong and rng.random() < 0.2)
    gone = frozenset(int(u) for u in wrong[:1])
    ref = ExplanationSearch(groups, ROBUST, solver="levels")
    prog = ExplanationSearch(groups, ROBUST, solver="milp")
    for args in updates(X, y, unit, demo):
        here = set(args[2].tolist())          # answers about placements seen so far
        k, g = kept & here, gone & here
        try:
            want = ref.update(*args, kept=k, excluded=g)
        except NoExplanation:       # answers that leave nothing to explain it
            with pytest.raises(NoExplanation):
                prog.update(*args, kept=k, excluded=g)
            break
        got = prog.update(*args, kept=k, excluded=g)
        assert got.cost == pytest.approx(want.cost, abs=1e-9)
        if want.complete:
            assert got.explanations == want.explanations


def test_a_hand_worked_case_where_more_demonstrations_overturn_the_cheap_rule():
    """
    Two features: the block's colour and the place's (groups 0 and 1).

    Two places (colours 0, 1), blocks B0 (colour 0) and B1 (colour 1); the rule is "same
    colour". Demonstrations 0, 1, 3 are right; in 2 block B0 (unit 4) went on the colour-1
    place. After demonstration 2 (3 demonstrations) the place colour alone, suspecting the
    two right B0 placements (units 0, 2), costs c_f + 2 c_m = 7.64 + 8.50 = 16.14 bits; the
    true rule with the mistake suspected costs 2 c_f + c_m = 19.53. The block's colour
    alone tells no block's places apart, so it explains nothing. One more right
    demonstration makes the cheap rule suspect three (c_f + 3 c_m = 20.39): the truth wins.
    """
    rows, labels, unit, demo = [], [], [], []
    for k, b0_place in enumerate([0, 0, 1, 0]):
        for b, colour in ((0, 0), (1, 1)):
            target = b0_place if b == 0 else 1
            for place in (0, 1):
                rows.append([colour, place])
                labels.append(int(place == target))
                unit.append(2 * k + b)
                demo.append(k)
    X, y, unit, demo = map(np.array, (rows, labels, unit, demo))
    c_f, c_m = ROBUST.feature, ROBUST.suspect
    for solver in ("levels", "milp"):
        search = ExplanationSearch([0, 1], ROBUST, solver=solver)
        three = demo <= 2
        got = search.update(X[three], y[three], unit[three], demo[three])
        assert got.cost == pytest.approx(c_f + 2 * c_m)
        assert got.explanations == (Explanation((1,), (0, 2)),)
        got = search.update(X, y, unit, demo)
        assert got.cost == pytest.approx(2 * c_f + c_m)
        assert got.explanations == (Explanation((0, 1), (4,)),)


SOLVERS = pytest.mark.parametrize("solver", ["levels", "milp"])


def hard_case(solver):
    """Return a matching-task problem, its optimum, and the steps the search took to it."""
    X, y, unit, demo, groups, _ = matching(7, demos=12, rate=0.12)
    budget = SolveBudget(10 ** 9)
    best = ExplanationSearch(groups, ROBUST, solver=solver).update(X, y, unit, demo,
                                                                   budget=budget)
    steps = budget.spent
    assert steps > 2 and best.certain      # else the deadlines below would not bite
    return (X, y, unit, demo), groups, best, steps


@SOLVERS
def test_at_the_deadline_the_best_explanation_found_is_reported_with_a_lower_bound(solver):
    args, groups, best, steps = hard_case(solver)
    for solves in (0, 1, steps // 2):
        search = ExplanationSearch(groups, ROBUST, solver=solver)
        got = search.update(*args, budget=SolveBudget(solves))
        assert not got.complete
        assert got.lower_bound <= best.cost + 1e-9 <= got.cost + 2e-9
        if not got.certain:
            (e,) = got.explanations
            assert got.cost == pytest.approx(ROBUST.cost(len(e.subset), len(e.suspects)))
        for e in got.explanations:
            assert valid_ref(args[0], args[1], args[2], e.subset, set(e.suspects), args[3])
    assert not ExplanationSearch(groups, ROBUST, solver=solver).update(
        *args, budget=SolveBudget(0)).certain


@SOLVERS
def test_cut_short_updates_carry_on_until_the_optimum_and_every_tie_are_proven(solver):
    """The same data again and again, each time with a third of the steps it takes at once."""
    args, groups, best, steps = hard_case(solver)
    search = ExplanationSearch(groups, ROBUST, solver=solver)
    bounds = []
    for _ in range(200):
        got = search.update(*args, budget=SolveBudget(max(steps // 3, 1)))
        bounds.append(got.lower_bound)
        if got.certain and got.complete:
            break
    assert got.certain and got.complete and len(bounds) > 1
    assert got.cost == pytest.approx(best.cost) and got.explanations == best.explanations
    assert bounds == sorted(bounds)         # each update starts from the last bound


@SOLVERS
def test_a_deadline_on_a_clock(solver):
    """The deadline in seconds, on an injected clock that jumps past it at the first look."""
    args, groups, best, _ = hard_case(solver)
    ticks = iter(range(0, 10_000, 10))
    search = ExplanationSearch(groups, ROBUST, solver=solver)
    got = search.update(*args, budget=Budget(5.0, clock=lambda: next(ticks)))
    assert not got.certain and got.lower_bound <= best.cost <= got.cost + 1e-9
    assert Budget(None).time_limit() is None and not Budget(None).expired()


def test_the_budget_bounds_the_clean_search_too():
    """
    A budget that runs out in the clean minimum's FOCUS search (one step per node).

    The answer is not certain, its bound holds and is more than nothing, its explanation
    holds; the next update goes on from the size proved and reaches the reference's answer.
    """
    checked = 0
    for seed in range(30):     # few demonstrations: often a clean explanation is left
        X, y, unit, demo, groups, _ = matching(seed, demos=6, rate=0.05)
        clean = SolveBudget(10 ** 9)
        try:
            IncrementalMinFeatures(FocusSolver(groups)).update(X, y, budget=clean)
        except NoConsistentSubset:     # mistakes that contradict: no clean explanation
            continue
        steps = clean.spent
        reference = ExplanationSearch(groups, ROBUST).update(X, y, unit, demo)
        for s in (1, steps // 2, steps - 1):
            search = ExplanationSearch(groups, ROBUST)
            got = search.update(X, y, unit, demo, budget=SolveBudget(s))
            assert not got.certain and not got.complete
            assert 0 < got.lower_bound <= reference.cost + 1e-9 <= got.cost + 2e-9
            (e,) = got.explanations
            assert valid_ref(X, y, unit, e.subset, set(e.suspects), demo)
            after = search.update(X, y, unit, demo)
            assert (after.cost, after.explanations) == (reference.cost, reference.explanations)
            checked += 1
    assert checked >= 24


def test_the_strategy_marks_a_model_found_at_its_deadline_or_step_limit_not_certain():
    X, y, unit, demo, groups, _ = matching(7, demos=12, rate=0.12)
    names = [f"object.a{j}" for j in range(5)] + [f"place.a{j}" for j in range(5)]

    def learn(**params):
        learner = IncrementalLearner(RobustStrategy(**params))
        out = []
        for k in range(int(demo.max()) + 1):
            rows = np.flatnonzero(demo == k)
            out.append(learner.add_demonstration(
                names, X[rows].tolist(), y[rows].tolist(), demonstration_id=f"d{k}",
                blocks=[f"b{u}" for u in unit[rows]],
                places=[f"p{i % 4}" for i in range(len(rows))]))
        return out

    exact = learn(deadline=None)
    reference = learn(solver="milp", deadline=None)
    for a, b in zip(exact, reference):
        assert a.certain and a.cost == pytest.approx(b.cost)
        assert (a.subset, a.alternatives, a.suspects) == (b.subset, b.alternatives, b.suspects)
    ticks = iter(range(0, 10_000_000, 1000))     # every look at the clock: 1000 s later
    cut = learn(clock=lambda: next(ticks), deadline=0.2)
    assert any(not u.certain for u in cut)
    for u, e in zip(cut, exact):
        assert u.cost_lower_bound <= e.cost + 1e-9 <= u.cost + 2e-9
        assert u.certain == (u.cost_lower_bound == u.cost)
        assert u.certain or any(s.criterion == "deadline" and "not certain" in s.reason
                                for s in u.steps)
    # The limit in search steps (the sweeps' deadline): the same cut every time, bounds
    # that hold, and no cut at all when the limit is never reached.
    stepped, again = learn(search_steps=3), learn(search_steps=3)
    assert [(u.subset, u.cost, u.cost_lower_bound, u.certain) for u in stepped] == \
        [(u.subset, u.cost, u.cost_lower_bound, u.certain) for u in again]
    assert any(not u.certain for u in stepped)
    for u, e in zip(stepped, exact):
        assert u.cost_lower_bound <= e.cost + 1e-9 <= u.cost + 2e-9
        assert u.certain or any(s.criterion == "deadline" and "(3 search steps)" in s.reason
                                for s in u.steps)
    unlimited = learn(search_steps=10 ** 9)
    assert [(u.subset, u.alternatives, u.suspects, u.cost, u.certain) for u in unlimited] == \
        [(u.subset, u.alternatives, u.suspects, u.cost, u.certain) for u in exact]


def test_the_deadline_is_checked():
    with pytest.raises(ValueError):
        RobustStrategy(deadline=0)
    for steps in (0, -1, 1.5, True, "10"):
        with pytest.raises(ValueError, match="search_steps"):
            RobustStrategy(search_steps=steps)
    with pytest.raises(ValueError, match="not both"):
        RobustStrategy(deadline=0.2, search_steps=100)
    with pytest.raises(ValueError):
        ExplanationSearch(None, ROBUST, solver="greedy")
