"""The page's document, built from a teaching session's state, without HTTP or DDS.

The scenarios (page_view_scenarios.py) must give, moment by moment, the JSON text of
page_views.jsonl: what the console sent before its view-building moved out of
``TeachingSession``, key order included.
"""
from __future__ import annotations

import json
from pathlib import Path
import sys

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from page_view_scenarios import SCENARIOS  # noqa: E402

CAPTURED = Path(__file__).parent / "page_views.jsonl"


def captured(name):
    lines = [json.loads(line) for line in CAPTURED.read_text().splitlines()]
    return [(d["moment"], d["view"]) for d in lines if d["scenario"] == name]


def view(session, has_image):
    return session.snapshot(has_image=has_image)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_each_moment_of_a_scenario_gives_the_captured_document(name):
    expected = captured(name)
    shown = SCENARIOS[name](view)
    assert [label for label, _ in shown] == [label for label, _ in expected]
    for (label, doc), (_, want) in zip(shown, expected):
        assert json.dumps(doc) == json.dumps(want), label
