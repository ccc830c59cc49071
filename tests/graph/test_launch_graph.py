"""
The launch file users run: ``pbd launch pbd_sim teach.launch.yaml`` end to end.

With ``follow_proposals`` the robot proposes every scene after the first (the proposer
node) and the instructor demonstrates those; the launch ends with the instructor, exit 0.
"""
from __future__ import annotations

from conftest import REPO


def test_active_teaching_through_the_launch_file(spawn, tmp_path):
    run = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                 "strategy:=exact", "follow_proposals:=true", "seed:=5",
                 f"database:={tmp_path / 'demos.sqlite3'}", "log_level:=warn"])
    code = run.wait(600)
    out = run.output()
    assert code == 0, out
    lines = [line for line in out.splitlines() if line.startswith("[instructor] demonstration ")]
    assert lines, out
    assert "(proposed scene)" not in lines[0]                  # the first is the instructor's
    assert all("(proposed scene)" in line for line in lines[1:])
    assert "verdict correct" in lines[-1]
    assert "is the true feature set" in out
    # every node of the file ran and was shut down cleanly with the instructor
    for node in ("world", "observer", "learner", "proposer", "executor"):
        assert f"[pbd launch] {node}: process has finished cleanly" in out, out


def test_ctrl_c_while_the_arm_moves_leaves_no_traceback(spawn, tmp_path, ros_node):
    # Issue 27: a SIGINT of the launch mid-goal printed tracebacks from the world and the
    # executor ("feedback publisher is invalid", InvalidHandle). The SIGINT is sent when
    # the world reports an arm phase of the executor's place_blocks goal.
    import signal

    from pbd_msgs.action import PlaceBlocks
    from pbd_tools import graph
    from pbd_tools.qos import action_feedback_profile

    moving = []
    ros_node.create_subscription(
        PlaceBlocks.Impl.FeedbackMessage, graph.PLACE_BLOCKS.feedback_topic,
        lambda msg: moving.append(msg.feedback.phase) if msg.feedback.phase != "done" else None,
        action_feedback_profile())
    run = spawn([str(REPO / "pbd"), "launch", "pbd_sim", "teach.launch.yaml",
                 "strategy:=exact", f"database:={tmp_path / 'demos.sqlite3'}"])
    assert ros_node.spin_until(lambda: moving or run.popen.poll() is not None, timeout=300), (
        run.output())
    assert moving, run.output()                     # the arm was moving
    run.send_signal(signal.SIGINT)
    run.wait(120)
    out = run.output()
    for sign in ("Traceback", "InvalidHandle", "is invalid", "Error raised in"):
        assert sign not in out, out
    for node in ("world", "observer", "learner", "proposer", "executor"):
        assert f"[pbd launch] {node}: process has finished cleanly" in out, out
