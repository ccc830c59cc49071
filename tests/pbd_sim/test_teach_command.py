"""
``pbd teach``'s defaults.

A person teaching by hand gets the strategy that asks about a block that looks misplaced
(``robust``); the scripted demo keeps the paper's.
"""
import argparse
from pathlib import Path

import yaml

from pbd_sim.commands import teach

LAUNCH = Path(__file__).resolve().parents[2] / "ros2_ws" / "src" / "pbd_sim" / "launch"


def launch_default(name: str, arg: str) -> str:
    document = yaml.safe_load((LAUNCH / name).read_text())
    return next(e["arg"]["default"] for e in document["launch"]
                if "arg" in e and e["arg"]["name"] == arg)


def test_teach_starts_with_robust_and_the_demo_with_paper():
    parser = argparse.ArgumentParser()
    teach.add_arguments(parser)
    assert parser.parse_args([]).strategy == "robust"
    assert parser.parse_args(["--strategy", "exact"]).strategy == "exact"
    assert launch_default("console.launch.yaml", "strategy") == "robust"
    assert launch_default("teach.launch.yaml", "strategy") == "paper"
