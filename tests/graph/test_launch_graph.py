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
