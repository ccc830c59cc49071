"""
The seed paper's experiments (Fig. 4, Fig. 5, Table II), over many seeds.

Every experiment is a pure function of an :class:`ExperimentConfig`: each seed gets its
own generator, ``default_rng(SeedSequence([seed_base, experiment, seed]))``
(:func:`.runner.paper_rng`), and per-seed results are gathered in seed order on
:class:`.runner.Workers`, so the numbers do not depend on ``jobs`` or on the cluster.

Protocols (the paper leaves these open; the choices are ours and stated here):

* **Fig. 4** -- accuracy against subset size. Eight features: the four of task1
  (object/place background colour and outside shape) and object/place bounding colour
  and inside shape. Per seed, ID3 is trained on ``fig4_train_demos`` random
  demonstrations and tested on ``fig4_test_demos`` fresh ones, for all 255 non-empty
  subsets.
* **Fig. 5** -- the loop's testing accuracy per demonstration (the previous model on the
  new demonstration, demonstrations 2..11) for the five tasks of ``TASKS``, random
  instructor.
* **Table II** -- task1, random against deliberate instructor. The instructor stops when
  the promising subset shown equals the true features and the loop has converged (test
  and training accuracy 100%), or after ``table2_max_demos`` (random, 24 as in the paper)
  or ``table2_max_deliberate`` (deliberate, 12: three times the paper's 4) demonstrations.

Column order matters because CMIM breaks ties by column order and many first-step MI
scores are exactly 0 in this domain. ``column_orders`` runs every learning experiment with
the domain's order ("fixed", object.background_color first) and with the columns shuffled
per seed ("shuffled"), which removes that advantage.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
import itertools
import os
from typing import Any, Callable, Sequence

import numpy as np

from pbd_learner.dataset import Dataset
from pbd_learner.forward_selection import TIE_NOTE
from pbd_learner.id3 import DecisionTree, training_accuracy
from pbd_learner.refinement import IncrementalLearner

from .runner import paper_rng, Workers
from .. import matching_task as mt
from ..instructors import DeliberateInstructor, RandomInstructor

__all__ = ["ExperimentConfig", "FIG4_FEATURES", "fig4", "fig5", "table2", "learning_trace"]

FIG4_FEATURES: tuple[str, ...] = tuple(
    f"{side}.{a}" for side in ("object", "place")
    for a in ("background_color", "bounding_color", "outside_shape", "inside_shape"))


@dataclass(frozen=True)
class ExperimentConfig:
    seeds: int = 100
    strategies: tuple[str, ...] = ("paper",)
    seed_base: int = 20260101
    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    column_orders: tuple[str, ...] = ("fixed", "shuffled")
    fig4_train_demos: int = 3
    fig4_test_demos: int = 10
    fig5_demos: int = 11
    table2_max_demos: int = 24          # random instructor (the paper stopped at 24)
    # deliberate instructor (the paper needed 4); its scene search is the slowest part of the run
    table2_max_deliberate: int = 12

    def rng(self, experiment: str, seed: int, *more: int) -> np.random.Generator:
        return paper_rng(self.seed_base, experiment, seed, *more)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("jobs")          # does not change results
        return d


def _per_seed(fn: Callable, config: ExperimentConfig, workers: Workers | None,
              desc: str) -> list:
    """Return ``[fn((config, seed)) for every seed]`` on ``workers`` (default: config.jobs)."""
    return (workers or Workers(config.jobs)).run(
        fn, [(config, s) for s in range(config.seeds)], desc=desc, unit="seed",
        chunksize=max(1, config.seeds // (4 * config.jobs)))


# --------------------------------------------------------------------------- helpers

def permute_record(record: dict, order: Sequence[int]) -> dict:
    """Return the same demonstration with its feature columns in ``order``."""
    return {"features": [record["features"][j] for j in order],
            "instances": [[row[j] for j in order] for row in record["instances"]],
            "labels": list(record["labels"])}


def column_order(kind: str, rng: np.random.Generator, d: int) -> list[int]:
    if kind == "fixed":
        return list(range(d))
    if kind == "shuffled":
        return [int(j) for j in rng.permutation(d)]
    raise ValueError(f"unknown column order {kind!r}; use 'fixed' or 'shuffled'")


def learning_trace(strategy: str, records: Sequence[dict], true_set: Sequence[str],
                   stop_when_found: bool = False) -> list[dict]:
    """
    Feed ``records`` to a fresh learner; one summary per demonstration.

    With ``stop_when_found`` the run ends at the first demonstration after which the
    subset equals ``true_set`` and the loop has converged (the instructor's stopping rule).
    """
    learner = IncrementalLearner(strategy)
    truth = frozenset(true_set)
    out = []
    for record in records:
        u = learner.add_record(record)
        out.append(_summary(u, truth))
        if stop_when_found and out[-1]["found"]:
            break
    return out


def _summary(u, truth: frozenset) -> dict:
    """Return what the experiments keep of one update, including how many additions were ties."""
    adds = [s for s in u.steps if s.phase == "sfs" and s.action == "add"]
    return {"demonstration": u.demonstration, "subset": sorted(u.subset),
            "train_accuracy": u.train_accuracy, "test_accuracy": u.test_accuracy,
            "converged": u.converged, "found": u.converged and frozenset(u.subset) == truth,
            "additions": len(adds), "tied_additions": sum(TIE_NOTE in s.reason for s in adds)}


# --------------------------------------------------------------------------- Fig. 4

def _fig4_seed(args: tuple[ExperimentConfig, int]) -> dict:
    config, seed = args
    rng = config.rng("fig4", seed)
    teacher = RandomInstructor(mt.PAPER_TASK, rng)
    records = [mt.demonstration_record(teacher.next_scene(), mt.PAPER_TASK)
               for _ in range(config.fig4_train_demos + config.fig4_test_demos)]
    cols = [list(mt.FEATURE_NAMES).index(f) for f in FIG4_FEATURES]
    rows = [[r[j] for j in cols] for rec in records for r in rec["instances"]]
    labels = [v for rec in records for v in rec["labels"]]
    n_train = sum(len(rec["labels"]) for rec in records[:config.fig4_train_demos])
    data = Dataset.empty(FIG4_FEATURES)
    data.append(FIG4_FEATURES, rows[:n_train], labels[:n_train])
    test_codes, test_y = data.encode(rows[n_train:]), np.asarray(labels[n_train:])
    train, test = [], []
    for subset in _all_subsets(FIG4_FEATURES):
        train.append(training_accuracy(data, subset))
        test.append(DecisionTree.fit(data, subset).accuracy(test_codes, test_y))
    return {"train": train, "test": test}


def _all_subsets(features: Sequence[str]) -> list[tuple[str, ...]]:
    return [s for k in range(1, len(features) + 1) for s in itertools.combinations(features, k)]


def fig4(config: ExperimentConfig, workers: Workers | None = None) -> dict:
    """Training and testing accuracy of every subset of the 8 features, per subset size."""
    per_seed = _per_seed(_fig4_seed, config, workers, "fig4")
    subsets = _all_subsets(FIG4_FEATURES)
    sizes = np.array([len(s) for s in subsets])
    train = np.array([p["train"] for p in per_seed])     # (seeds, 255)
    test = np.array([p["test"] for p in per_seed])
    true_index = subsets.index(tuple(f for f in FIG4_FEATURES
                                     if f in mt.PAPER_TASK.relevant_features))
    by_size = []
    for k in range(1, len(FIG4_FEATURES) + 1):
        m = sizes == k
        tr, te = train[:, m], test[:, m]
        by_size.append({
            "size": k, "subsets": int(m.sum()),
            "train_mean": float(tr.mean()), "test_mean": float(te.mean()),
            # spread over seeds of the per-seed mean over subsets of this size
            "train_seed_p10": float(np.percentile(tr.mean(axis=1), 10)),
            "train_seed_p90": float(np.percentile(tr.mean(axis=1), 90)),
            "test_seed_p10": float(np.percentile(te.mean(axis=1), 10)),
            "test_seed_p90": float(np.percentile(te.mean(axis=1), 90)),
            "test_best_mean": float(te.max(axis=1).mean()),
            "share_train_100": float((tr == 1.0).mean()),
            "share_test_100": float((te == 1.0).mean()),
        })
    return {
        "experiment": "fig4", "config": config.to_dict(), "features": list(FIG4_FEATURES),
        "true_features": list(mt.PAPER_TASK.relevant_features), "by_size": by_size,
        "true_subset": {"train_mean": float(train[:, true_index].mean()),
                        "test_mean": float(test[:, true_index].mean()),
                        "rate_test_100": float((test[:, true_index] == 1.0).mean())},
    }


# --------------------------------------------------------------------------- Fig. 5

def _fig5_seed(args: tuple[ExperimentConfig, int]) -> dict:
    config, seed = args
    out: dict[str, dict[str, list]] = {}
    for t, (name, rule) in enumerate(sorted(mt.TASKS.items())):
        rng = config.rng("fig5", seed, t)
        teacher = RandomInstructor(rule, rng)
        records = [mt.demonstration_record(teacher.next_scene(), rule)
                   for _ in range(config.fig5_demos)]
        for kind in config.column_orders:
            order = column_order(kind, rng, len(mt.FEATURE_NAMES))
            permuted = [permute_record(r, order) for r in records]
            for strategy in config.strategies:
                out.setdefault(f"{strategy}|{kind}", {})[name] = learning_trace(
                    strategy, permuted, rule.relevant_features)
    return out


def fig5(config: ExperimentConfig, workers: Workers | None = None) -> dict:
    """Compute testing accuracy per demonstration for the five tasks (random instructor)."""
    per_seed = _per_seed(_fig5_seed, config, workers, "fig5")
    runs = []
    for key in per_seed[0]:
        strategy, kind = key.split("|")
        for task in sorted(mt.TASKS):
            traces = [p[key][task] for p in per_seed]
            test = np.array([[d["test_accuracy"] for d in tr[1:]] for tr in traces])
            final = [tr[-1] for tr in traces]
            truth = set(mt.TASKS[task].relevant_features)
            runs.append({
                "strategy": strategy, "column_order": kind, "task": task,
                "true_features": sorted(truth),
                "demonstrations": list(range(2, config.fig5_demos + 1)),
                "test_mean": test.mean(axis=0).tolist(),
                "test_p25": np.percentile(test, 25, axis=0).tolist(),
                "test_p75": np.percentile(test, 75, axis=0).tolist(),
                "rate_test_100": (test == 1.0).mean(axis=0).tolist(),
                "tied_additions": tie_share(traces),
                "final": {
                    "rate_test_100": rate([f["test_accuracy"] == 1.0 for f in final]),
                    "rate_train_100": rate([f["train_accuracy"] == 1.0 for f in final]),
                    "rate_subset_is_true": rate([set(f["subset"]) == truth for f in final]),
                    "rate_true_within_subset": rate([truth <= set(f["subset"]) for f in final]),
                    "subset_size_mean": float(np.mean([len(f["subset"]) for f in final])),
                    "subset_size_sd": float(np.std([len(f["subset"]) for f in final])),
                },
            })
    return {"experiment": "fig5", "config": config.to_dict(), "runs": runs}


# --------------------------------------------------------------------------- Table II

def _table2_seed(args: tuple[ExperimentConfig, int]) -> dict:
    config, seed = args
    rule = mt.PAPER_TASK
    out: dict[str, list] = {}
    for i, (label, cls, cap) in enumerate((
            ("random", RandomInstructor, config.table2_max_demos),
            ("deliberate", DeliberateInstructor, config.table2_max_deliberate))):
        rng = config.rng("table2", seed, i)
        teacher = cls(rule, rng)
        records: list[dict] = []
        pending = {(s, k): None for s in config.strategies for k in config.column_orders}
        orders = {k: column_order(k, rng, len(mt.FEATURE_NAMES)) for k in config.column_orders}
        # Demonstrations are drawn lazily: the instructor stops when every run has stopped.
        learners = {key: IncrementalLearner(key[0]) for key in pending}
        traces: dict[tuple, list] = {key: [] for key in pending}
        truth = frozenset(rule.relevant_features)
        while len(records) < cap and any(v is None for v in pending.values()):
            record = mt.demonstration_record(teacher.next_scene(), rule)
            records.append(record)
            for key, done in pending.items():
                if done is not None:
                    continue
                u = learners[key].add_record(permute_record(record, orders[key[1]]))
                traces[key].append(_summary(u, truth))
                if traces[key][-1]["found"]:
                    pending[key] = u.demonstration
        for (strategy, kind), trace in traces.items():
            out[f"{strategy}|{kind}|{label}"] = trace
    return out


def table2(config: ExperimentConfig, workers: Workers | None = None) -> dict:
    """Random against deliberate instructor on task1: demonstrations needed, sets found."""
    per_seed = _per_seed(_table2_seed, config, workers, "table2")
    truth = sorted(mt.PAPER_TASK.relevant_features)
    rows = []
    for key in per_seed[0]:
        strategy, kind, instructor = key.split("|")
        traces = [p[key] for p in per_seed]
        found = [tr[-1]["found"] for tr in traces]
        needed = [tr[-1]["demonstration"] for tr, f in zip(traces, found) if f]
        first_conv = [next((d for d in tr if d["converged"]), None) for tr in traces]
        finals = [tuple(tr[-1]["subset"]) for tr in traces]
        counts: dict[tuple, int] = {}
        for s in finals:
            counts[s] = counts.get(s, 0) + 1
        common = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))[:3]
        rows.append({
            "strategy": strategy, "column_order": kind, "instructor": instructor,
            "max_demonstrations": (config.table2_max_demos if instructor == "random"
                                   else config.table2_max_deliberate),
            "rate_true_set_found": rate(found),
            "demonstrations_needed": summary(needed),
            "rate_converged_once": rate([c is not None for c in first_conv]),
            "first_convergence": summary([c["demonstration"] for c in first_conv if c]),
            "rate_true_set_at_first_convergence": rate(
                [c is not None and c["subset"] == truth for c in first_conv]),
            "final_subset_size": summary([len(s) for s in finals]),
            "tied_additions": tie_share(traces),
            "most_common_final_sets": [{"subset": list(s), "runs": n} for s, n in common],
        })
    return {"experiment": "table2", "config": config.to_dict(), "true_features": truth,
            "rows": rows}


# --------------------------------------------------------------------------- statistics

def tie_share(traces: Sequence[Sequence[dict]]) -> dict[str, float]:
    """Share of SFS additions, over all runs and demonstrations, decided by a tie."""
    adds = sum(d["additions"] for tr in traces for d in tr)
    tied = sum(d["tied_additions"] for tr in traces for d in tr)
    return {"additions": adds, "tied": tied, "share": tied / adds if adds else float("nan")}


def rate(flags: Sequence[bool]) -> dict[str, float]:
    """Share of True with a Wilson 95% interval."""
    n = len(flags)
    k = int(sum(bool(f) for f in flags))
    if n == 0:
        return {"k": 0, "n": 0, "rate": float("nan"), "ci95": [float("nan")] * 2}
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return {"k": k, "n": n, "rate": p, "ci95": [max(0.0, centre - half), min(1.0, centre + half)]}


def summary(values: Sequence[float]) -> dict[str, float]:
    """Median, quartiles, mean and count of a sample (NaN when empty)."""
    if not len(values):
        nan = float("nan")
        return {"n": 0, "median": nan, "p25": nan, "p75": nan, "mean": nan, "min": nan, "max": nan}
    v = np.asarray(values, dtype=float)
    return {"n": int(v.size), "median": float(np.median(v)), "p25": float(np.percentile(v, 25)),
            "p75": float(np.percentile(v, 75)), "mean": float(v.mean()),
            "min": float(v.min()), "max": float(v.max())}


EXPERIMENTS: dict[str, Callable[..., dict]] = {  # (config, workers=None) -> result
    "fig4": fig4, "fig5": fig5, "table2": table2}
