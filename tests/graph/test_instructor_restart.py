"""
The scripted instructor SIGKILLed mid-teaching and restarted with its session.

World, observer, learner, proposer, executor and the instructor (following the robot's
proposals), every node its own process over DDS. The instructor is killed as soon as it
has judged its first execution (it is then saving the verdict or demonstrating), started
again with the same ``session``, killed again while it waits for the robot's execution of
its second demonstration, and started once more: each time it takes up its saved
progress, and the teaching finishes and learns. No demonstration is given twice, no scene
is demonstrated
twice, every execution is judged exactly once. Started once more, the instructor of the
finished session ends at once with the same exit status.
"""
from __future__ import annotations

import collections
import json
import os
import re

from conftest import node_command, placement_questions, wait_until

SESSION = "instructor-restart"


def _start_graph(spawn, ros_node, tmp_path, strategy: str, use_arm: bool) -> None:
    """Start world, observer, learner, proposer and executor, ready for an instructor."""
    from pbd_tools import graph

    world = spawn(node_command("pbd_sim", "world", image_width=0))
    spawn(node_command("pbd_sim", "observer"))
    learner = spawn(node_command("pbd_learner", "learner", database=tmp_path / "demos.sqlite3",
                                 fresh_start=True, strategy=strategy))
    spawn(node_command("pbd_sim", "proposer"))
    spawn(node_command("pbd_sim", "executor", use_arm=use_arm, seed=500))
    world.wait_for_output("tabletop ready")
    learner.wait_for_output("stored demonstrations")
    # Placements are not latched: the observer must hear them from the first one on.
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(graph.PLACEMENTS.path) > 0
                               and ros_node.count_publishers(graph.PLACEMENTS.path) > 0, 60)
    ros_node.spin_until(lambda: False, 2.0)   # and the world's writer its reader (discovery)


def test_killed_instructor_resumes_its_session_and_the_robot_learns(
        spawn, graph_client, ros_node, tmp_path):
    from pbd_msgs.msg import Demonstration, Judgment
    from pbd_tools import graph
    from pbd_tools.qos import profile

    demonstrations, judgments = [], []
    ros_node.create_subscription(Demonstration, graph.DEMONSTRATIONS.path,
                                 demonstrations.append, profile(graph.DEMONSTRATIONS, 100))
    ros_node.create_subscription(Judgment, graph.JUDGMENTS.path, judgments.append,
                                 profile(graph.JUDGMENTS, 100))
    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    # With the arm: an execution lasts long enough for the second kill to fall in it.
    _start_graph(spawn, ros_node, tmp_path, "paper", use_arm=True)

    instructor_cmd = node_command("pbd_sim", "instructor", instructor="deliberate", seed=3,
                                  follow_proposals=True, max_demonstrations=16,
                                  session=SESSION)
    first = spawn(instructor_cmd, env=env)
    first.wait_for_output("demonstration 1: ", 300)
    first.kill()

    # Killed again while it waits for the robot's execution of demonstration 2.
    second = spawn(instructor_cmd, env=env)
    state = tmp_path / "pbd" / "sessions" / SESSION / "instructor.json"

    def waiting_for_execution_2():
        saved = json.loads(state.read_text())
        return (saved["demonstrations"] == 2 and saved["current"] is None
                and saved["pending"] and saved["pending"]["verdict"] is None)
    wait_until(waiting_for_execution_2, 300, "the wait for the execution of demonstration 2")
    second.kill()

    last = spawn(instructor_cmd, env=env)
    code = last.wait(900)
    out = last.output()
    runs = [first.output(), second.output(), out]
    assert code == 0, "\n----\n".join(runs)
    assert "summary: learned task1" in out, out
    assert "resuming: 2 demonstrations given" in out and "waiting for the execution after " \
        "demonstration 2" in out, out

    # Every demonstration given once, each of its own scene, and all of them learnt.
    final = graph_client.wait_model(lambda m: m.converged)
    ros_node.spin_until(lambda: len({d.demonstration_id for d in demonstrations})
                        >= final.demonstrations, 30)
    given = collections.Counter(d.demonstration_id for d in demonstrations)
    assert all(n == 1 for n in given.values()), given
    assert len({d.scene_id for d in demonstrations}) == len(given) == final.demonstrations
    # Each demonstration's verdict line: 1..n, none missing (one may be printed by both
    # processes when the kill fell between giving the verdict and saving it).
    both = "".join(runs)
    numbers = {int(n) for n in re.findall(r"^demonstration (\d+)(?: \(proposed scene\))?: "
                                          r"subset", both, re.M)}
    assert numbers == set(range(1, final.demonstrations + 1)), both
    # Every execution judged exactly once: one verdict published per execution id, and the
    # executions the instructor judged are those of the verdict lines.
    assert ros_node.spin_until(lambda: len(judgments) >= len(numbers), 30)
    judged = collections.Counter(j.execution_id for j in judgments)
    assert all(n == 1 for n in judged.values()) and len(judged) == len(numbers), judged
    assert "[judgment refused" not in both, both

    # The session's teaching ended: started again, the instructor ends at once, the same way.
    again = spawn(instructor_cmd, env=env)
    assert again.wait(120) == 0, again.output()
    assert "this session's teaching ended already (exit 0)" in again.output()


def test_killed_instructor_keeps_its_mistake_and_answers_about_it_truthfully(
        spawn, ros_node, tmp_path):
    """
    Killed right after it drew its mistake (demonstrating it): not drawn again.

    And the robot's question about it is answered "mistake" by the restarted instructor.
    """
    env = {**os.environ, "ROS_HOME": str(tmp_path)}
    _start_graph(spawn, ros_node, tmp_path, "robust", use_arm=False)
    teaching = {"mistakes": 1, "answer_questions": True, "session": "instructor-mistake"}
    instructor_cmd = node_command("pbd_sim", "instructor", **teaching)
    # The first instructor demonstrates with the arm: the mistake is drawn (and printed)
    # before the scene's five placements, which by hand take milliseconds, so a kill that
    # lands after the line could otherwise come after the finish. With the arm the
    # demonstration is still in progress for seconds after the line.
    first = spawn(node_command("pbd_sim", "instructor", **teaching, use_arm=True), env=env)
    first.wait_for_output(" by mistake ", 300)
    first.kill()

    last = spawn(instructor_cmd, env=env)
    code = last.wait(900)
    out = last.output()
    both = first.output() + out
    assert code == 0, both
    assert "resuming: " in out and "in progress" in out, out
    mistakes = re.findall(r"^demonstration (\d+): (b\d) put on (p\d) by mistake", both, re.M)
    assert len(mistakes) == 1, both          # drawn once, and carried out once
    n, block, put = mistakes[0]
    asked = placement_questions(out)
    hits = [a for a in asked if a[1].endswith(f"-{int(n):03d}") and a[2] == block]
    assert len(hits) == 1 and (hits[0][3], hits[0][5]) == (put, "mistake"), asked
    assert "[answer refused" not in both
    assert "1 placement demonstrated wrong on purpose" in out, out


def test_a_bad_session_id_is_refused_clearly_and_nothing_is_written(spawn, tmp_path):
    # Refused at start (exit 2), naming the id and what a session id is, before the
    # instructor demonstrates or writes anything: no folder outside the sessions' one.
    instructor = spawn(node_command("pbd_sim", "instructor", session="../elsewhere"),
                       env={**os.environ, "ROS_HOME": str(tmp_path)})
    assert instructor.wait(120) == 2, instructor.output()
    out = instructor.output()
    assert "bad session id '../elsewhere': use 1-100 letters, digits" in out, out
    assert "teaching task1" not in out and not (tmp_path / "pbd").exists()
