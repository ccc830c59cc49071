"""
The documentation says what the code does.

Graph tables from pbd_tools.graph and the nodes' parameter declarations, links that
resolve, a README a newcomer can read.
"""
from __future__ import annotations

import importlib
from pathlib import Path
import re

import pytest

from pbd_tools import graph

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"
NODE_MODULES = {"learner": "pbd_learner.nodes.learner_node", "world": "pbd_sim.nodes.world_node",
                "executor": "pbd_sim.nodes.executor_node",
                "observer": "pbd_sim.nodes.observer_node",
                "instructor": "pbd_sim.nodes.instructor_node",
                "proposer": "pbd_sim.nodes.proposer_node", "console": "pbd_sim.nodes.console_node",
                "perception": "pbd_sim.nodes.perception_node"}


def test_graph_md_lists_every_topic_service_and_action_as_graph_py_names_them():
    text = (DOCS / "graph.md").read_text()
    for t in graph.TOPICS:
        assert (f"| `{t.path}` | `{t.type}` | {t.qos}, depth {t.depth} | {t.publisher} | "
                f"{t.description} |") in text, t.path
    for s in (*graph.SERVICES, *graph.ACTIONS):
        assert f"| `{s.path}` | `{s.type}` | {s.server} | {s.description} |" in text, s.path
    listed = set(re.findall(r"^\| `(/[a-z_/]+)` \|", text, flags=re.M))
    assert listed == ({t.path for t in graph.TOPICS} | {s.path for s in graph.SERVICES}
                      | {a.path for a in graph.ACTIONS})


@pytest.mark.parametrize("node", sorted(NODE_MODULES))
def test_graph_md_lists_every_parameter_of_every_node(node):
    text = (DOCS / "graph.md").read_text()
    section = text.split(f"### {node}\n", 1)[1].split("\n### ", 1)[0]
    declared = importlib.import_module(NODE_MODULES[node]).PARAMETERS
    for p in declared:
        row = f"| `{p.name}` | `{p.default!r}` |"
        assert row in section, f"{node}: {row}"
    assert len(re.findall(r"^\| `[a-z_]+` \|", section, flags=re.M)) == len(declared)


def markdown_files():
    return [REPO / "README.md", *sorted(DOCS.glob("*.md")),
            *sorted((REPO / "results").glob("*/README.md")),
            *sorted((REPO / "ros2_ws" / "src").glob("*/README.md"))]


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_relative_links_resolve(path):
    text = path.read_text()
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        assert (path.parent / target).exists(), f"{path.name} links {target}"


def test_the_readme_is_short_and_starts_with_the_map():
    text = (REPO / "README.md").read_text()
    assert len(text.encode()) <= 10_500
    assert "make demo" in text and "make test" in text
    assert text.index("## Repository") < text.index("## What `make demo` shows")
