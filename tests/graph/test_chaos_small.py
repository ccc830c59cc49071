"""
The fault matrix, small: each node SIGKILLed once during a scripted teaching (``exact``).

It runs benchmarks/chaos.py's own trial (:func:`chaos.run_trial`: a bag recorded
throughout, teach.launch.yaml's graph and instructor with respawn, one SIGKILL) and its
checks: the run learns, no demonstration lost or counted twice, no execution judged twice
or left unjudged, no id with two contents. The kill comes right after the instructor's
first demonstration is judged, so it falls in the middle of the teaching on any machine.
A run with no kill must pass the same checks, and each check must catch a bag tampered
to break it: the harness itself is tested too.
"""
from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path
import sys

import pytest

from conftest import PBD

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("chaos", REPO / "benchmarks" / "chaos.py")
chaos = importlib.util.module_from_spec(_spec)
sys.modules["chaos"] = chaos   # its dataclasses look their module up there
_spec.loader.exec_module(chaos)
# The installed pbd, as the other graph tests run it (conftest.PBD): ./pbd checks the set-up
# first, three or four times a trial here; ./pbd itself is tested by make demo's tests.
chaos.PBD = str(PBD)

STRATEGY = "exact"


def explain(outcome) -> str:
    """Say why a trial failed, with the end of its launcher output."""
    tail = "\n".join(outcome.log.read_text(encoding="utf-8").splitlines()[-40:])
    return f"{outcome.outcome}: {'; '.join(outcome.failures)}\n--- {outcome.log}:\n{tail}"


def test_the_recorder_has_caught_up_once_every_start_has_an_announcement_after_it():
    caught_up = chaos.recorder_caught_up
    assert caught_up([], [])
    assert caught_up([1.0, 2.0], [1.5, 2.5])
    assert caught_up([1.0, 2.0], [2.5, 2.6])      # the first one announced late
    assert not caught_up([1.0, 2.0], [1.5])       # the second start not announced
    assert not caught_up([1.0, 2.0, 9.0], [1.5, 2.5, 3.0])   # a respawn at 9 not yet
    assert caught_up([1.0, 2.0, 9.0], [1.5, 2.5, 9.4])
    assert not caught_up([1.0], [0.5])            # an announcement before it is another's


def test_a_process_that_has_ended_is_not_waited_for():
    # the first world killed 0.6 s after its start, maybe before the recorder saw it
    lines = [(1.0, "[pbd launch] world: started with pid 11"),
             (1.0, "[pbd launch] observer: started with pid 12"),
             (1.6, "[pbd launch] world: process has died [pid 11, exit code -9]"),
             (1.6, "[pbd launch] world: respawning in 1 s"),
             (2.6, "[pbd launch] world: respawned with pid 13"),
             (3.0, "[pbd launch] proposer: started with pid 14"),
             (9.0, "[pbd launch] proposer: process has finished cleanly [pid 14]")]
    assert chaos.living_starts(lines) == [1.0, 2.6]
    assert chaos.recorder_caught_up(chaos.living_starts(lines), [1.5, 3.1])
    assert not chaos.recorder_caught_up([t for t, line in lines if "with pid" in line],
                                        [1.5, 3.1])


def test_a_run_without_a_kill_passes_and_each_check_catches_a_tampered_bag(tmp_path):
    outcome = chaos.run_trial(chaos.Trial(STRATEGY, None), tmp_path / "none")
    assert outcome.outcome == "pass", explain(outcome)
    assert outcome.demonstrations >= 1 and outcome.executions >= 1
    topics = chaos.read_bag(tmp_path / "none" / "bag")
    assert chaos.check_bag(topics)[0] == []

    def broken(topic, change) -> list[str]:
        copy = {name: list(messages) for name, messages in topics.items()}
        copy[topic] = change(copy[topic])
        return chaos.check_bag(copy)[0]

    def again(messages, **changes):   # the first message again, with other content
        return messages + [dataclasses.replace(messages[0], **changes)]

    first = topics["/pbd/demonstrations"][0]
    assert any("demonstration id" in f for f in
               broken("/pbd/demonstrations", lambda m: again(m, scene_id="elsewhere")))
    assert any("(lost)" in f for f in broken(      # one the learner never counted
        "/pbd/demonstrations",
        lambda m: m + [dataclasses.replace(first, demonstration_id="demo-extra")]))
    assert any("(counted twice)" in f for f in broken("/pbd/model", lambda m: [
        dataclasses.replace(x, demonstrations=x.demonstrations + 1) for x in m]))
    assert any("lists" in f and "twice" in f for f in broken("/pbd/history", lambda m: [
        dataclasses.replace(x, demonstrations=list(x.demonstrations) * 2) for x in m]))
    assert any("model revision" in f for f in
               broken("/pbd/model", lambda m: again(m, train_accuracy=0.25)))
    assert any("execution id" in f for f in
               broken("/pbd/executions", lambda m: again(m, scene_id="elsewhere")))
    assert any("judged twice" in f for f in broken(
        "/pbd/judgments", lambda m: again(m, correct=not m[0].correct)))
    assert any("left unjudged" in f for f in broken("/pbd/judgments", lambda m: m[1:]))
    assert any("scene id" in f for f in
               broken("/pbd/scene", lambda m: again(m, seed=m[0].seed + 1)))
    assert any("proposal id" in f for f in
               broken("/pbd/proposal", lambda m: again(m, seed=m[0].seed + 1)))


@pytest.mark.parametrize("node", chaos.NODES)
def test_a_node_killed_once_mid_teaching_leaves_the_run_whole(node, tmp_path):
    outcome = chaos.run_trial(chaos.Trial(STRATEGY, node, 0.0, anchor="first judgment"),
                              tmp_path / node)
    assert outcome.killed_pid is not None, explain(outcome)
    assert outcome.respawn_s is not None, explain(outcome)     # respawn brought it back
    assert outcome.outcome == "pass", explain(outcome)
