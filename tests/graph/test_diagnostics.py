"""
``/diagnostics``: every node of the real graph reports its health the standard way.

All seven nodes run as processes (world, observer, learner, executor, proposer, the
scripted instructor teaching task1, and the console on a free port). The test reads
``/diagnostics`` with a plain rclpy subscription of default QoS and ``diagnostic_msgs``
only, as ``ros2 topic echo /diagnostics`` or a diagnostic aggregator would: no project
code on the reading side. Every node's ``DiagnosticStatus`` arrives, named after the
node, and the learner's carries what ``/pbd/status`` says (level, message and the
demonstration id as ``subject``): /pbd/status is a mirror of the same reports.
"""
from __future__ import annotations

from conftest import node_command

NODES = ("world", "observer", "learner", "executor", "proposer", "instructor", "console")


def test_every_node_of_the_graph_publishes_its_status_on_diagnostics(
        module_spawn, ros_node, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from pbd_msgs.msg import NodeStatus

    seen: list = []
    ros_node.create_subscription(DiagnosticArray, "/diagnostics",
                                 lambda msg: seen.extend(msg.status), 50)
    statuses: list = []
    ros_node.create_subscription(
        NodeStatus, "/pbd/status", statuses.append,
        QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL))

    db = tmp_path / "demos.sqlite3"
    for pkg, exe, params in (
            ("pbd_sim", "world", {}), ("pbd_sim", "observer", {}),
            ("pbd_learner", "learner", {"database": db, "fresh_start": True}),
            ("pbd_sim", "executor", {"use_arm": False}),
            ("pbd_sim", "proposer", {}), ("pbd_sim", "console", {"port": 0}),
            ("pbd_sim", "instructor", {"step_timeout": 300.0})):
        module_spawn(node_command(pkg, exe, **params))

    def names():
        return {s.name for s in seen}

    wanted = {f"/pbd/{n}" for n in NODES}
    assert ros_node.spin_until(lambda: wanted <= names(), 120), \
        f"no status on /diagnostics from {sorted(wanted - names())}"
    for status in seen:
        assert status.level in (DiagnosticStatus.OK, DiagnosticStatus.WARN,
                                DiagnosticStatus.ERROR, DiagnosticStatus.STALE)
        assert status.hardware_id and status.message
        assert [v.key for v in status.values] == ["subject", "reports"]
    world = [s for s in seen if s.name == "/pbd/world"]
    # the simulator, and the camera's renderer (egl or tiny) and noise preset
    assert all(s.hardware_id.startswith("pybullet tabletop; camera ") for s in world)

    # The learner's report of the instructor's first demonstration, on both topics.
    def learnt(s):
        return (s.name == "/pbd/learner" and s.message.startswith("demonstration ")
                and {v.key: v.value for v in s.values}["subject"])
    assert ros_node.spin_until(lambda: any(learnt(s) for s in seen), 180), \
        f"no learner report of a demonstration on /diagnostics: {[s.message for s in seen]}"
    diag = next(s for s in seen if learnt(s))
    subject = {v.key: v.value for v in diag.values}["subject"]
    assert subject.startswith("demo-") and diag.level == DiagnosticStatus.OK

    # (the observer reports the same demonstration id too: the learner's own report)
    # (the learner may have reported the same id before, e.g. "held demonstration ..." while
    # the observer's schema was on its way: the mirror of this report has its message)
    def mirrored(s):
        return s.subject == subject and s.node == diag.name and s.message == diag.message

    assert ros_node.spin_until(lambda: any(mirrored(s) for s in statuses), 30)
    mirror = next(s for s in statuses if mirrored(s))
    assert (mirror.node, mirror.level, mirror.message) == (
        diag.name, ord(diag.level), diag.message)
