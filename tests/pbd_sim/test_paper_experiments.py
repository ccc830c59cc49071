"""The experiment runner: deterministic across worker counts, and writes its three files."""
import json

import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.experiments import paper
from pbd_sim.experiments.report import write_result

SMALL = {"seeds": 2, "fig4_train_demos": 2, "fig4_test_demos": 2, "fig5_demos": 3,
         "table2_max_demos": 3, "table2_max_deliberate": 2}


def test_results_do_not_depend_on_the_number_of_jobs():
    one = paper.fig5(paper.ExperimentConfig(jobs=1, **SMALL))
    two = paper.fig5(paper.ExperimentConfig(jobs=2, **SMALL))
    assert one == two
    assert {(r["column_order"], r["task"]) for r in one["runs"]} == {
        (o, t) for o in ("fixed", "shuffled") for t in mt.TASKS}


def test_permuted_columns_keep_each_value_with_its_feature():
    rec = mt.demonstration_record(mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0)),
                                  mt.PAPER_TASK)
    order = paper.column_order("shuffled", np.random.default_rng(1), len(rec["features"]))
    perm = paper.permute_record(rec, order)
    assert sorted(perm["features"]) == sorted(rec["features"])
    for row, prow in zip(rec["instances"], perm["instances"]):
        assert dict(zip(perm["features"], prow)) == dict(zip(rec["features"], row))


def test_rate_has_a_wilson_interval():
    r = paper.rate([True] * 3 + [False])
    assert r["rate"] == 0.75 and r["k"] == 3 and r["n"] == 4
    # Wilson 95% interval for 3/4 (textbook value 0.301-0.954)
    assert r["ci95"] == pytest.approx([0.3006, 0.9544], abs=1e-3)


@pytest.mark.parametrize("name", ["fig4", "table2"])
def test_each_experiment_writes_json_markdown_and_png(name, tmp_path):
    config = paper.ExperimentConfig(jobs=1, **SMALL)
    result = paper.EXPERIMENTS[name](config)
    paths = write_result(result, tmp_path, "./pbd experiment test")
    assert [p.name for p in paths] == [f"{name}.json", f"{name}.md", f"{name}.png"]
    data = json.loads(paths[0].read_text())
    assert data["command"] == "./pbd experiment test" and data["config"]["seeds"] == 2
    assert "./pbd experiment test" in paths[1].read_text()
    assert paths[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
